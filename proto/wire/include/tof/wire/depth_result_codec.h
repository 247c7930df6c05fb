#pragma once
// tof::DepthMaps <-> the array fields of tof.v1.DepthResult, and the stage
// timings.
//
// On the wire: depth_m and amplitude float32 [max_paths][rows][cols]
// (NaN depth / 0 amplitude = no path), path_count uint8 [rows][cols],
// quality float32 [rows][cols] (the relative residual, 0 best); rows and
// cols are macro-pixels.

#include "tof/depth_maps.h"
#include "tof/pipeline.h"
#include "tof/status.h"
#include "tof/v1/reconstruction.pb.h"

namespace tof::wire {

// Writes depth_m, amplitude, path_count and quality of `out` (other fields
// untouched). INVALID_ARGUMENT when the vectors' sizes disagree with
// rows, cols and max_paths.
Status DepthMapsToProto(const DepthMaps& maps, v1::DepthResult* out);

// Reads and cross-checks the four arrays (same rows and cols everywhere,
// max_paths from depth_m). Errors name "<field>.depth_m" etc.
StatusOr<DepthMaps> DepthMapsFromProto(const v1::DepthResult& result,
                                       std::string_view field = "result");

// Core stage timings plus the server-measured queue wait and total, seconds.
void StageTimingsToProto(const StageTimings& stages,
                         double queue_wait_seconds,
                         double total_seconds,
                         v1::StageTimings* out);

}  // namespace tof::wire
