#pragma once
// The bookkeeping of one Reconstruct stream, shared by the thread-per-stream
// runner (stream_runner.h) and the completion-queue driver
// (async_stream_runner.h): the frames in flight (sent, not yet answered) in
// send order, results matched against them, and the StreamRunReport. Not
// thread-safe; a caller on two threads guards every call with one mutex.

#include <chrono>
#include <cstdint>
#include <deque>

#include <grpcpp/grpcpp.h>

#include "tof/client/stream_runner.h"
#include "tof/status.h"
#include "tof/v1/reconstruction.pb.h"

namespace tof::client::internal {

class StreamLedger final {
 public:
  using Clock = std::chrono::steady_clock;

  // What the sink of a result is told.
  struct Answer {
    std::uint64_t index = 0;  // the frame's source index
    double latency_s = 0;     // send -> result, s; 0 for an unexpected result
  };

  // Frame `index` (with `frame_id`) was handed to gRPC at `now`.
  void Sent(std::uint64_t index, std::uint64_t frame_id, Clock::time_point now);

  // True when `max_in_flight` > 0 and that many frames await results.
  bool WindowFull(std::uint32_t max_in_flight) const {
    return max_in_flight > 0 && in_flight_.size() >= max_in_flight;
  }

  // A result arrived at `now`: matched against the oldest frame in flight
  // (a different frame_id, or none in flight, counts as out of order; with
  // none in flight the index is the result's position in the stream) and
  // counted by its status_code.
  Answer Received(const tof::v1::DepthResult& result, Clock::time_point now);

  // The frame source failed; the stream sends no more frames.
  void SourceFailed(Status status) {
    report_.source_status = std::move(status);
  }

  // The stream's final status; returns the report (the ledger is spent).
  StreamRunReport Finish(const grpc::Status& status);

 private:
  struct InFlight {
    std::uint64_t index;
    std::uint64_t frame_id;
    Clock::time_point sent_at;
  };

  std::deque<InFlight> in_flight_;
  StreamRunReport report_;
  Clock::time_point first_send_{};
  Clock::time_point last_result_{};
};

}  // namespace tof::client::internal
