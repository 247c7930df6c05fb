#pragma once
// tof.v1.Reconstruction on the gRPC callback API.
//
// Reconstruct: one reactor per stream. The first request must carry the
// StreamConfig (a bad one ends the stream with INVALID_ARGUMENT naming the
// field); every later request a RawFrame. A frame of at most
// inline_max_subpixels subpixels is reconstructed in one piece on the gRPC
// thread whose read delivered it, after that thread has started the
// stream's next read (so consecutive frames of one stream run on different
// threads): no hand-off and no wake-up per frame, which on small frames
// are a large share of the server's CPU (docs/performance-log.md). Larger
// frames go to the worker pool and are split over it. The results leave in
// frame order, one write in flight at a time. A stream has at most
// max_in_flight frames read but not yet answered, and before each frame read it
// takes room in the server-wide InFlightBudget (the largest request its
// geometry allows; in_flight_budget.h): when either is full the reactor does
// not read, so HTTP/2 flow control pushes back on the client. A stream parked
// for the budget starts its read as soon as room is given back (never
// fails the frame). A malformed frame gets status_code/error_message in its
// own result and the stream goes on. Client cancellation and deadlines end
// the stream; the session, and the stream's bytes in the budget, are freed
// once the last frame referencing it has returned.
//
// Admission: at most max_streams streams are open at once; one more ends
// at once with RESOURCE_EXHAUSTED naming --max-streams. Drain() (server
// shutdown) makes every stream stop reading, answer each frame it has read
// and end with UNAVAILABLE "tof-server draining: ..." (OK when its client
// had half-closed and every frame was read); streams opened after it get
// that UNAVAILABLE at once.
//
// ReconstructFrame: the same for one frame; a malformed frame is reported
// in the result (RPC status OK), a bad config as the RPC status.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <set>

#include "tof/server/calibration_store.h"
#include "tof/server/in_flight_budget.h"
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
  // Frames reconstructed on the gRPC thread that read them (the rest: pool).
  std::atomic<std::int64_t> frames_inline{0};
};

class ReconstructStream;  // one Reconstruct stream (reconstruction_service.cc)

// Both methods are registered raw (see reconstruction_service.cc): a request
// that does not parse gets INVALID_ARGUMENT, in its place in a stream.
class ReconstructionService final
    : public v1::Reconstruction::WithRawCallbackMethod_Reconstruct<
          v1::Reconstruction::WithRawCallbackMethod_ReconstructFrame<
              v1::Reconstruction::Service>> {
 public:
  // All pointers must outlive every RPC (and every pool task) of the service.
  // inline_max_subpixels: see above; 0 sends every frame to the pool.
  // max_streams >= 1: Reconstruct streams open at once (--max-streams).
  ReconstructionService(const CalibrationStore* store,
                        WorkerPool* pool,
                        Metrics* metrics,
                        InFlightBudget* budget,
                        SessionLimits limits,
                        std::size_t inline_max_subpixels,
                        unsigned max_streams);

  grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* Reconstruct(
      grpc::CallbackServerContext* context) override;

  // request_bytes: a ReconstructFrameRequest; *response_bytes: a DepthResult.
  grpc::ServerUnaryReactor* ReconstructFrame(
      grpc::CallbackServerContext* context,
      const grpc::ByteBuffer* request_bytes,
      grpc::ByteBuffer* response_bytes) override;

  // Starts draining (see above). Returns at once; idempotent; safe from any
  // thread except a gRPC reaction of this service.
  void Drain();

  const ReconstructionStats& stats() const { return stats_; }

 private:
  friend class ReconstructStream;
  const CalibrationStore* store_;
  WorkerPool* pool_;
  Metrics* metrics_;
  InFlightBudget* budget_;
  SessionLimits limits_;
  std::size_t inline_max_subpixels_;
  unsigned max_streams_;
  ReconstructionStats stats_;
  std::mutex streams_mu_;
  std::set<ReconstructStream*> streams_;  // live reactors; guarded
  bool draining_ = false;                 // guarded by streams_mu_
};

}  // namespace tof::server
