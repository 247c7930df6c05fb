#pragma once
// The bookkeeping of one Reconstruct stream, shared by the thread-per-stream
// runner (stream_runner.h) and the completion-queue driver
// (async_stream_runner.h), across the streams that failover opens for it:
// the frames in flight (sent, not yet answered) in send order with the
// requests to re-send them, results matched against them, and the
// StreamRunReport. Not thread-safe; a caller on two threads guards every
// call with one mutex.

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "tof/client/stream_runner.h"
#include "tof/status.h"
#include "tof/v1/reconstruction.pb.h"

namespace tof::client::internal {

class StreamLedger final {
 public:
  using Clock = std::chrono::steady_clock;
  using Request = std::shared_ptr<const tof::v1::ReconstructRequest>;

  // What the sink of a result is told.
  struct Answer {
    bool deliver = true;      // false: a duplicate, not for the sink
    std::uint64_t index = 0;  // the frame's source index
    double latency_s = 0;     // first send -> result, s; 0 if unexpected
  };

  // Frame `index` (with `frame_id`) was handed to gRPC at `now`; `request`
  // is kept for re-sending (null: not retained).
  void Sent(std::uint64_t index,
            std::uint64_t frame_id,
            Clock::time_point now,
            Request request = nullptr);

  // True when `max_in_flight` > 0 and that many frames await results.
  bool WindowFull(std::uint32_t max_in_flight) const {
    return max_in_flight > 0 && in_flight_.size() >= max_in_flight;
  }
  bool HasUnanswered() const { return !in_flight_.empty(); }

  // A result arrived at `now`. Matched against the oldest frame in flight;
  // one whose frame_id is in flight further back counts as out of order and
  // is taken as the oldest's; one for no frame in flight is a duplicate
  // (failover re-sent a frame whose first result had arrived) and is not
  // delivered. Counted by its status_code.
  Answer Received(const tof::v1::DepthResult& result, Clock::time_point now);

  // The requests of the frames in flight, oldest first, for a new stream;
  // counts them as re-sent and the new stream as a reconnect.
  std::vector<Request> Reconnect();
  // Calibration version the stream's first result named (0: none yet).
  std::uint32_t calibration_version() const { return calibration_version_; }
  // Results received since the last Reconnect (backoff resets on progress).
  std::uint64_t received_since_reconnect() const { return since_reconnect_; }
  // The server (gRPC peer) of the current call, once per call: call it with
  // the peer when a result arrives and server_noted() is false.
  bool server_noted() const { return server_noted_; }
  void NoteServer(std::string peer) {
    report_.servers.push_back(std::move(peer));
    server_noted_ = true;
  }

  // The report so far.
  const StreamRunReport& report() const { return report_; }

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
    Request request;
  };

  std::deque<InFlight> in_flight_;
  StreamRunReport report_;
  Clock::time_point first_send_{};
  Clock::time_point last_result_{};
  std::uint32_t calibration_version_ = 0;
  bool saw_result_ = false;
  std::uint64_t since_reconnect_ = 0;
  bool server_noted_ = false;
};

// The config of the stream failover opens: `config` with calibration_version
// pinned to the version the first stream's results named, when it asked for
// the latest.
tof::v1::StreamConfig FailoverConfig(const tof::v1::StreamConfig& config,
                                     const StreamLedger& ledger);

}  // namespace tof::client::internal
