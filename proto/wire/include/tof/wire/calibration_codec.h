#pragma once
// tof.v1.Calibration <-> tof::CalibrationData, and the calibration id rule.
//
// Arrays on the wire: irf_gains complex128 [N], compensation and
// pdf_compensation complex128 [N][N], depth_pdf_m and depth_pdf float64 [K]
// (same K); every one may be absent. The frequency plan follows
// FrequencyPlanFromProto's defaults (absent -> 4 MHz, l = 1..16).

#include <string_view>

#include "tof/calibration.h"
#include "tof/status.h"
#include "tof/v1/calibration.pb.h"

namespace tof::wire {

inline constexpr std::size_t kMaxCalibrationIdLength = 64;

// Ids are [A-Za-z0-9._-]{1,64} and not "." or ".." (they name directories
// of the calibration store, so no path traversal is possible).
bool IsValidCalibrationId(std::string_view id);
// INVALID_ARGUMENT naming `field` unless IsValidCalibrationId(id).
Status ValidateCalibrationId(std::string_view id, std::string_view field);

// Converts and validates (shapes against the plan, then
// tof::ValidateCalibration). Errors name fields below `field`, e.g.
// "calibration.irf_gains: expected 16 entries, got 8". The id is not checked
// here (an empty id is allowed); see ValidateCalibrationId.
StatusOr<CalibrationData> CalibrationFromProto(
    const v1::Calibration& calibration, std::string_view field = "calibration");

// Writes id, version, frequency_plan and the arrays of `data` into `out`
// (empty core arrays become absent wire arrays). sensor_id, metadata and
// create_time_ns of `out` are left as they are.
void CalibrationToProto(const CalibrationData& data, v1::Calibration* out);

}  // namespace tof::wire
