#pragma once
// A reconstruction session: the validated stream configuration, the
// calibration snapshot it was opened with and the pipeline built from both.
// Shared by the streaming and the unary RPC; immutable once opened, so every
// worker thread may use it concurrently.

#include <grpcpp/support/status.h>

#include <chrono>
#include <cstddef>
#include <memory>

#include "tof/calibration.h"
#include "tof/cancellation.h"
#include "tof/pipeline.h"
#include "tof/server/calibration_store.h"
#include "tof/server/metrics.h"
#include "tof/v1/reconstruction.pb.h"
#include "tof/wire/stream_config.h"
#include "tof/worker_pool.h"

namespace tof::server {

using Clock = std::chrono::steady_clock;

struct SessionLimits {
  unsigned max_in_flight = 8;         // cap (and default) per stream
  std::size_t max_message_bytes = 0;  // 0 = unchecked
  // Cadzow work per frame, macro-pixels x iterations (ServerOptions).
  std::uint64_t max_cadzow_pixel_iterations = 0;  // 0 = unchecked
};

struct Session {
  wire::StreamSettings settings;
  std::shared_ptr<const CalibrationData> calibration;  // null = none
  std::shared_ptr<const Pipeline> pipeline;
  unsigned max_in_flight = 1;
  // The largest request a valid frame of this geometry makes (float32
  // samples plus message framing), what a stream reserves of
  // --max-in-flight-bytes before each read.
  std::size_t frame_request_bytes = 0;
};

// Validates `config` (INVALID_ARGUMENT naming the field), resolves the
// calibration snapshot (NOT_FOUND naming config.calibration_id), builds the
// pipeline (its errors keep their code, prefixed "config: ") and checks that
// a frame and its result fit in limits.max_message_bytes (INVALID_ARGUMENT
// naming config.sensor).
grpc::Status OpenSession(const v1::StreamConfig& config,
                         const CalibrationStore& store,
                         const SessionLimits& limits,
                         Session* session);

// Reconstructs one frame into `out`: echoes frame_id and capture_time_ns,
// sets calibration id/version, method, refinements and timings, and either
// the depth arrays (status_code 0) or status_code + error_message for a
// malformed frame. Records the frame in `metrics` (may be null).
// `received` is when the frame arrived, `started` when a worker took it.
// Once `cancellation` (may be null) is cancelled the frame stops (status_code
// CANCELLED, no arrays) and is recorded in no frame metric: its call ends
// CANCELLED, which tof_rpc_errors_total counts.
void ProcessFrame(const Session& session,
                  const v1::RawFrame& frame,
                  WorkerPool* pool,
                  Metrics* metrics,
                  Clock::time_point received,
                  Clock::time_point started,
                  const Cancellation* cancellation,
                  v1::DepthResult* out);

// Bytes of a result for `settings` (the packed arrays), for the size check.
std::size_t ResultBytes(const wire::StreamSettings& settings);

}  // namespace tof::server
