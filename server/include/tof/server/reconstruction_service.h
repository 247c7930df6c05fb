#pragma once
// tof.v1.Reconstruction on the gRPC callback API.
//
// Reconstruct: one reactor per stream. The first request must carry the
// StreamConfig (a bad one ends the stream with INVALID_ARGUMENT naming the
// field); every later request a RawFrame. Frames go to the worker pool; the
// results leave in frame order, one write in flight at a time. A stream has
// at most max_in_flight frames read but not yet answered: when it is full
// the reactor stops reading, so HTTP/2 flow control pushes back on the
// client (memory per stream is bounded by max_in_flight frames + results).
// A malformed frame gets status_code/error_message in its own result and
// the stream goes on. Client cancellation and deadlines end the stream; the
// session is freed once the last pool task referencing it has returned.
//
// ReconstructFrame: the same for one frame; a malformed frame is reported
// in the result (RPC status OK), a bad config as the RPC status.

#include <atomic>
#include <cstdint>

#include "tof/server/calibration_store.h"
#include "tof/server/metrics.h"
#include "tof/server/session.h"
#include "tof/v1/reconstruction.grpc.pb.h"
#include "tof/worker_pool.h"

namespace tof::server {

// Counters for tests and logs (the Prometheus metrics carry the same data).
struct ReconstructionStats {
  std::atomic<std::int64_t> live_streams{0};  // reactors not yet destroyed
  std::atomic<std::int64_t> frames_read{0};   // frames accepted, all streams
  std::atomic<std::int64_t> peak_stream_in_flight{0};  // max over streams
};

class ReconstructionService final
    : public v1::Reconstruction::CallbackService {
 public:
  // All pointers must outlive every RPC (and every pool task) of the service.
  ReconstructionService(const CalibrationStore* store,
                        WorkerPool* pool,
                        Metrics* metrics,
                        SessionLimits limits);

  grpc::ServerBidiReactor<v1::ReconstructRequest, v1::DepthResult>*
  Reconstruct(grpc::CallbackServerContext* context) override;

  grpc::ServerUnaryReactor* ReconstructFrame(
      grpc::CallbackServerContext* context,
      const v1::ReconstructFrameRequest* request,
      v1::DepthResult* response) override;

  const ReconstructionStats& stats() const { return stats_; }

 private:
  friend class ReconstructStream;
  const CalibrationStore* store_;
  WorkerPool* pool_;
  Metrics* metrics_;
  SessionLimits limits_;
  ReconstructionStats stats_;
};

}  // namespace tof::server
