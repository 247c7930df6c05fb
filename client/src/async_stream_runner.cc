#include "tof/client/async_stream_runner.h"

#include <grpc/support/time.h>
#include <grpcpp/alarm.h>
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <deque>
#include <memory>
#include <random>
#include <utility>

#include "stream_ledger.h"
#include "tof/client/channel.h"

namespace tof::client {
namespace {

using internal::StreamLedger;
using Clock = StreamLedger::Clock;
using Call = grpc::ClientAsyncReaderWriterInterface<tof::v1::ReconstructRequest,
                                                    tof::v1::DepthResult>;

// How often the stop flag is polled while streams wait.
constexpr std::chrono::milliseconds kStopPollPeriod{25};

// A deadline `delay` from now on gRPC's monotonic clock (<= 0: now).
gpr_timespec MonotonicDeadlineIn(Clock::duration delay) {
  const std::int64_t ns = std::max<std::int64_t>(
      0, std::chrono::duration_cast<std::chrono::nanoseconds>(delay).count());
  return gpr_time_add(gpr_now(GPR_CLOCK_MONOTONIC),
                      gpr_time_from_nanos(ns, GPR_TIMESPAN));
}

enum class Event {
  kStarted,
  kWritten,
  kRead,
  kPaced,
  kHalfClosed,
  kFinished,
  kBackoff,
  kStopPoll,
};

struct Stream;

// What a completion-queue tag points at: an operation of one stream, or the
// stop poll (no stream).
struct Tag {
  Stream* stream;
  Event event;
};

// One stream's state, across the calls that failover opens for it. Send
// side: the config write, the frames to re-send, then new frames (one write
// or one pacing alarm at a time), then WritesDone. Receive side: one Read
// always outstanding until it fails, which means the call is over; Finish is
// issued once nothing else is outstanding. A call that ends with a failover
// status while frames are unanswered or to come is replaced by a new one
// after a backoff alarm.
struct Stream {
  const RequestSource* source = nullptr;
  const ResultSink* sink = nullptr;  // nullptr or empty = none
  std::unique_ptr<grpc::ClientContext> context;
  std::unique_ptr<Call> call;
  StreamLedger ledger;
  tof::v1::ReconstructRequest config_request;  // the current call's first write
  std::deque<StreamLedger::Request> resend;    // written after the config
  tof::v1::DepthResult result;                 // the outstanding Read's buffer
  grpc::Alarm pace;
  grpc::Alarm backoff;
  grpc::Status status;  // filled by Finish
  StreamRunReport report;
  Clock::time_point schedule_start{};  // t_0 of t_i = t_0 + i / rate_hz
  std::uint64_t next_index = 0;
  std::uint32_t attempts_without_progress = 0;
  // Frame next_index, produced and waiting for its due time (valid until
  // the source is called again), or null.
  const tof::v1::ReconstructRequest* ready = nullptr;
  bool source_done = false;     // exhausted, failed or stopped
  bool started = false;         // StartCall completed
  bool config_written = false;  // frames may follow on this call
  bool scheduled = false;       // schedule_start is set
  bool sending = true;          // more frames (or the half-close) may follow
  bool write_pending = false;   // the config or a frame
  bool pace_pending = false;
  bool half_close_pending = false;
  bool read_over = false;  // a Read failed: no more results
  bool finish_pending = false;
  bool backoff_pending = false;
  bool done = false;  // `report` is final

  Tag started_tag{this, Event::kStarted};
  Tag written_tag{this, Event::kWritten};
  Tag read_tag{this, Event::kRead};
  Tag paced_tag{this, Event::kPaced};
  Tag half_closed_tag{this, Event::kHalfClosed};
  Tag finished_tag{this, Event::kFinished};
  Tag backoff_tag{this, Event::kBackoff};
};

class Driver final {
 public:
  Driver(const tof::v1::StreamConfig& config, const StreamRunOptions& options)
      : config_(config), options_(options), rng_(std::random_device{}()) {
    if (options.deadline_s > 0) {
      deadline_ =
          Clock::now() + std::chrono::duration_cast<Clock::duration>(
                             std::chrono::duration<double>(options.deadline_s));
    }
  }

  std::vector<StreamRunReport> Run(tof::v1::Reconstruction::StubInterface& stub,
                                   std::span<const RequestSource> sources,
                                   std::span<const ResultSink> sinks) {
    stub_ = &stub;
    for (std::size_t i = 0; i < sources.size(); ++i) {
      auto& s = *streams_.emplace_back(std::make_unique<Stream>());
      s.source = &sources[i];
      s.sink = i < sinks.size() ? &sinks[i] : nullptr;
      *s.config_request.mutable_config() = config_;
      StartCall(stub, s);
    }
    active_ = streams_.size();
    if (options_.stop != nullptr && active_ > 0) ArmStopPoll();
    void* tag = nullptr;
    bool ok = false;
    while ((active_ > 0 || stop_poll_pending_) && cq_.Next(&tag, &ok)) {
      Handle(*static_cast<Tag*>(tag), ok);
    }
    // Nothing is outstanding any more; this only lets the queue go.
    cq_.Shutdown();
    while (cq_.Next(&tag, &ok)) {
    }
    std::vector<StreamRunReport> reports;
    reports.reserve(streams_.size());
    for (auto& s : streams_) reports.push_back(std::move(s->report));
    return reports;
  }

 private:
  bool Stopped() const {
    return options_.stop != nullptr && options_.stop->load();
  }

  // A new call for `s` (its first, or one failover opens).
  void StartCall(tof::v1::Reconstruction::StubInterface& stub, Stream& s) {
    // A finished call lives in its context's arena: it goes first.
    s.call.reset();
    s.context = std::make_unique<grpc::ClientContext>();
    if (deadline_ != Clock::time_point::max()) {
      SetDeadline(
          std::chrono::duration<double>(deadline_ - Clock::now()).count(),
          s.context.get());
    }
    s.call = stub.PrepareAsyncReconstruct(s.context.get(), &cq_);
    s.started = false;
    s.config_written = false;
    s.sending = !s.source_done || !s.resend.empty();
    s.read_over = false;
    s.call->StartCall(&s.started_tag);
  }

  // The call of `s` ended with `s.status`: a new call after a backoff, or
  // the stream's end.
  void OnCallFinished(Stream& s) {
    const bool work_left = s.ledger.HasUnanswered() || !s.source_done;
    grpc::Status status = s.status;
    if (!status.ok() && IsFailoverStatus(status) && !work_left) {
      status = grpc::Status::OK;  // every frame was answered before it went
    }
    if (!status.ok() && IsFailoverStatus(status) &&
        s.ledger.report().reconnects < options_.failover.max_reconnects &&
        Clock::now() < deadline_) {
      s.attempts_without_progress = s.ledger.received_since_reconnect() > 0
                                        ? 1
                                        : s.attempts_without_progress + 1;
      const double wait_s = FailoverBackoffSeconds(
          options_.failover, s.attempts_without_progress, jitter_(rng_));
      s.backoff_pending = true;
      s.backoff.Set(
          &cq_,
          MonotonicDeadlineIn(std::chrono::duration_cast<Clock::duration>(
              std::chrono::duration<double>(wait_s))),
          &s.backoff_tag);
      return;
    }
    s.done = true;
    s.report = s.ledger.Finish(status);
    if (--active_ == 0 && stop_poll_pending_) stop_poll_.Cancel();
  }

  void Reconnect(Stream& s) {
    *s.config_request.mutable_config() =
        internal::FailoverConfig(config_, s.ledger);
    const std::vector<StreamLedger::Request> unanswered = s.ledger.Reconnect();
    s.resend.assign(unanswered.begin(), unanswered.end());
    StartCall(*stub_, s);
  }

  void ArmStopPoll() {
    stop_poll_pending_ = true;
    stop_poll_.Set(&cq_, MonotonicDeadlineIn(kStopPollPeriod), &stop_poll_tag_);
  }

  void Handle(Tag& tag, bool ok) {
    const Clock::time_point now = Clock::now();
    if (tag.event == Event::kStopPoll) {
      OnStopPoll(ok, now);
      return;
    }
    Stream& s = *tag.stream;
    switch (tag.event) {
      case Event::kStarted:
        s.started = true;
        if (!ok) {  // the call never started; Finish has its status
          s.sending = false;
          s.read_over = true;
          break;
        }
        s.write_pending = true;
        s.call->Write(s.config_request, &s.written_tag);
        s.call->Read(&s.result, &s.read_tag);
        break;
      case Event::kWritten:
        s.write_pending = false;
        if (!ok) {
          // The call is broken; a frame that never left stays in flight
          // and counts as lost.
          s.sending = false;
        } else if (!s.config_written) {
          s.config_written = true;
          if (!s.scheduled) {
            s.scheduled = true;
            s.schedule_start = now;
          }
        }
        break;
      case Event::kRead:
        if (!ok) {
          s.read_over = true;
          if (s.pace_pending) s.pace.Cancel();
          break;
        }
        {
          if (!s.ledger.server_noted()) s.ledger.NoteServer(s.context->peer());
          const StreamLedger::Answer answer = s.ledger.Received(s.result, now);
          if (answer.deliver && s.sink != nullptr && *s.sink) {
            (*s.sink)(answer.index, s.result, answer.latency_s);
          }
        }
        s.call->Read(&s.result, &s.read_tag);
        break;
      case Event::kPaced:  // fired, or cancelled by a stop or the call's end
        s.pace_pending = false;
        break;
      case Event::kHalfClosed:
        s.half_close_pending = false;
        break;
      case Event::kFinished:
        s.finish_pending = false;
        OnCallFinished(s);
        return;
      case Event::kBackoff:
        s.backoff_pending = false;
        Reconnect(s);
        return;
      case Event::kStopPoll:
        return;  // handled above
    }
    Advance(s, now);
  }

  // A stop wakes streams that wait for their schedule or their window.
  void OnStopPoll(bool ok, Clock::time_point now) {
    stop_poll_pending_ = false;
    if (!ok) return;  // cancelled: every stream is done
    if (Stopped()) {
      for (auto& s : streams_) {
        if (s->pace_pending) {
          s->pace.Cancel();
        } else {
          Advance(*s, now);
        }
      }
    }
    if (active_ > 0) ArmStopPoll();
  }

  // Issues what stream `s` can do next: a frame, the half-close, or Finish.
  void Advance(Stream& s, Clock::time_point now) {
    if (!s.started || s.finish_pending || s.backoff_pending || s.done) return;
    const auto send_side_idle = [&] {
      return !s.write_pending && !s.pace_pending && !s.half_close_pending;
    };
    if (s.sending && send_side_idle()) {
      if (s.read_over) {
        s.sending = false;  // the call is over: nothing more may be written
      } else if (!s.resend.empty()) {
        s.write_pending = true;
        s.call->Write(*s.resend.front(), &s.written_tag);
        s.resend.pop_front();
      } else if (s.source_done || !SendNext(s, now)) {
        s.source_done = true;
        s.sending = false;
        s.half_close_pending = true;
        s.call->WritesDone(&s.half_closed_tag);
      }
    }
    if (s.read_over && !s.sending && send_side_idle()) {
      s.finish_pending = true;
      s.call->Finish(&s.status, &s.finished_tag);
    }
  }

  // Writes stream `s`'s next frame, or sets its pacing alarm, or leaves it
  // waiting for its window (a result reopens it). Returns false when the
  // stream has nothing more to send: stopped, the source is exhausted or
  // failed. A paced frame is produced once the window has room and then
  // waits for its due time, so the end of the source is known right after
  // the last frame has gone out, not one period later (as the blocking
  // runner does).
  bool SendNext(Stream& s, Clock::time_point now) {
    if (Stopped()) return false;
    if (s.ledger.WindowFull(options_.max_in_flight)) return true;
    if (s.ready == nullptr) {
      StatusOr<const tof::v1::ReconstructRequest*> request =
          (*s.source)(s.next_index);
      if (!request.ok()) {
        s.ledger.SourceFailed(request.status());
        return false;
      }
      if (*request == nullptr) return false;
      s.ready = *request;
      now = Clock::now();  // producing the frame took time
    }
    if (options_.rate_hz > 0) {
      const std::chrono::duration<double> offset_s(
          static_cast<double>(s.next_index) / options_.rate_hz);
      const Clock::time_point due =
          s.schedule_start +
          std::chrono::duration_cast<Clock::duration>(offset_s);
      if (now < due) {
        s.pace_pending = true;
        s.pace.Set(&cq_, MonotonicDeadlineIn(due - now), &s.paced_tag);
        return true;
      }
    }
    if (Stopped()) return false;  // raised while the frame was produced
    // Kept for re-sending when failover may need it; the copy is what goes
    // out, so the source may rewrite its request at once.
    StreamLedger::Request kept =
        options_.failover.max_reconnects > 0
            ? std::make_shared<const tof::v1::ReconstructRequest>(*s.ready)
            : nullptr;
    s.ledger.Sent(
        s.next_index, s.ready->frame().frame_id(), Clock::now(), kept);
    ++s.next_index;
    s.write_pending = true;
    s.call->Write(kept ? *kept : *s.ready, &s.written_tag);
    s.ready = nullptr;
    return true;
  }

  // Declared first: destroyed after the calls that use it.
  grpc::CompletionQueue cq_;
  const tof::v1::StreamConfig config_;
  const StreamRunOptions& options_;
  Clock::time_point deadline_ = Clock::time_point::max();
  tof::v1::Reconstruction::StubInterface* stub_ = nullptr;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> jitter_{0.0, 1.0};
  std::vector<std::unique_ptr<Stream>> streams_;
  std::size_t active_ = 0;  // streams not yet done
  grpc::Alarm stop_poll_;
  Tag stop_poll_tag_{nullptr, Event::kStopPoll};
  bool stop_poll_pending_ = false;
};

}  // namespace

RequestSource RequestsFromFrames(FrameSource frames) {
  // Each copy of the source owns its request.
  return [frames = std::move(frames),
          request = tof::v1::ReconstructRequest()](std::uint64_t index) mutable
         -> StatusOr<const tof::v1::ReconstructRequest*> {
    StatusOr<bool> more = frames(index, request.mutable_frame());
    if (!more.ok()) return more.status();
    if (!*more) return static_cast<const tof::v1::ReconstructRequest*>(nullptr);
    return &request;
  };
}

std::vector<StreamRunReport> RunReconstructStreamsAsync(
    tof::v1::Reconstruction::StubInterface& stub,
    const tof::v1::StreamConfig& config,
    std::span<const RequestSource> sources,
    std::span<const ResultSink> sinks,
    const StreamRunOptions& options) {
  Driver driver(config, options);
  return driver.Run(stub, sources, sinks);
}

}  // namespace tof::client
