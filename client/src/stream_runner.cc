#include "tof/client/stream_runner.h"

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <random>
#include <thread>

#include "stream_ledger.h"
#include "tof/client/channel.h"
#include "tof/wire/enums.h"

namespace tof::client {

using internal::StreamLedger;
using Clock = StreamLedger::Clock;

std::string RpcCodeName(int code) {
  if (auto name = wire::GrpcCodeName(code)) return std::string(*name);
  return "CODE_" + std::to_string(code);
}

namespace {

// What the streams of one run share: the ledger, the source's position and
// the pacing schedule, across the streams that failover opens.
struct RunState {
  std::mutex mutex;
  std::condition_variable window_open;
  StreamLedger ledger;           // guarded by `mutex`
  std::uint64_t next_index = 0;  // the source's next frame
  bool source_done = false;      // exhausted, failed or stopped
  Clock::time_point schedule_start{};
  bool schedule_started = false;
};

bool Stopped(const StreamRunOptions& options) {
  return options.stop != nullptr && options.stop->load();
}

// One stream: the config, the re-sent frames, then new frames from the
// source on a writer thread while this thread reads results. Returns the
// stream's status.
grpc::Status RunOneStream(tof::v1::Reconstruction::StubInterface& stub,
                          const tof::v1::StreamConfig& config,
                          std::vector<StreamLedger::Request> resend,
                          const FrameSource& source,
                          const ResultSink& sink,
                          const StreamRunOptions& options,
                          Clock::time_point deadline,
                          RunState& run) {
  grpc::ClientContext context;
  if (deadline != Clock::time_point::max()) {
    SetDeadline(std::chrono::duration<double>(deadline - Clock::now()).count(),
                &context);
  }
  std::unique_ptr<grpc::ClientReaderWriterInterface<tof::v1::ReconstructRequest,
                                                    tof::v1::DepthResult>>
      stream = stub.Reconstruct(&context);
  bool reader_done = false;  // guarded by run.mutex
  const bool retain = options.failover.max_reconnects > 0;

  std::thread writer([&] {
    tof::v1::ReconstructRequest config_request;
    *config_request.mutable_config() = config;
    if (!stream->Write(config_request)) {
      stream->WritesDone();
      return;
    }
    for (const StreamLedger::Request& r : resend) {
      if (!stream->Write(*r)) {
        stream->WritesDone();
        return;
      }
    }
    {
      std::lock_guard lock(run.mutex);
      if (!run.schedule_started) {
        run.schedule_started = true;
        run.schedule_start = Clock::now();
      }
    }
    tof::v1::ReconstructRequest request;
    for (;;) {
      std::uint64_t i = 0;
      {
        std::lock_guard lock(run.mutex);
        if (run.source_done) break;
        i = run.next_index;
      }
      if (Stopped(options)) break;
      StatusOr<bool> more = source(i, request.mutable_frame());
      if (!more.ok() || !*more) {
        std::lock_guard lock(run.mutex);
        if (!more.ok()) run.ledger.SourceFailed(more.status());
        run.source_done = true;
        break;
      }
      if (options.rate_hz > 0) {
        std::this_thread::sleep_until(
            run.schedule_start +
            std::chrono::duration_cast<Clock::duration>(
                std::chrono::duration<double>(i / options.rate_hz)));
      }
      // A stop raised while this frame was produced or awaited its slot.
      if (Stopped(options)) break;
      StreamLedger::Request kept =
          retain ? std::make_shared<const tof::v1::ReconstructRequest>(request)
                 : nullptr;
      {
        std::unique_lock lock(run.mutex);
        run.window_open.wait(lock, [&] {
          return reader_done || !run.ledger.WindowFull(options.max_in_flight);
        });
        if (reader_done) break;
        run.ledger.Sent(i, request.frame().frame_id(), Clock::now(), kept);
        ++run.next_index;
      }
      // A frame that never left stays in flight: re-sent after a failover,
      // else counted as lost.
      if (!stream->Write(kept ? *kept : request)) break;
    }
    {
      std::lock_guard lock(run.mutex);
      if (Stopped(options)) run.source_done = true;
    }
    stream->WritesDone();
  });

  tof::v1::DepthResult result;
  while (stream->Read(&result)) {
    StreamLedger::Answer answer;
    {
      std::lock_guard lock(run.mutex);
      if (!run.ledger.server_noted()) run.ledger.NoteServer(context.peer());
      answer = run.ledger.Received(result, Clock::now());
    }
    run.window_open.notify_one();
    if (answer.deliver && sink) sink(answer.index, result, answer.latency_s);
  }
  {
    std::lock_guard lock(run.mutex);
    reader_done = true;
  }
  run.window_open.notify_all();
  // Read() returned false: the call is over, so a Write still pending in
  // the writer fails and the thread ends.
  writer.join();
  return stream->Finish();
}

}  // namespace

StreamRunReport RunReconstructStream(
    tof::v1::Reconstruction::StubInterface& stub,
    const tof::v1::StreamConfig& config,
    const FrameSource& source,
    const ResultSink& sink,
    const StreamRunOptions& options) {
  const Clock::time_point deadline =
      options.deadline_s > 0
          ? Clock::now() +
                std::chrono::duration_cast<Clock::duration>(
                    std::chrono::duration<double>(options.deadline_s))
          : Clock::time_point::max();
  RunState run;
  std::mt19937_64 rng(std::random_device{}());
  std::uniform_real_distribution<double> jitter(0.0, 1.0);
  std::vector<StreamLedger::Request> resend;
  tof::v1::StreamConfig stream_config = config;
  std::uint32_t attempts_without_progress = 0;
  for (;;) {
    grpc::Status status = RunOneStream(stub,
                                       stream_config,
                                       std::move(resend),
                                       source,
                                       sink,
                                       options,
                                       deadline,
                                       run);
    // The writer thread has ended: this thread alone uses `run` now.
    if (!status.ok() && IsFailoverStatus(status) &&
        !run.ledger.HasUnanswered() && run.source_done) {
      status = grpc::Status::OK;  // every frame was answered before it went
    }
    if (status.ok() || !IsFailoverStatus(status) ||
        run.ledger.report().reconnects >= options.failover.max_reconnects ||
        Clock::now() >= deadline) {
      return run.ledger.Finish(status);
    }
    attempts_without_progress = run.ledger.received_since_reconnect() > 0
                                    ? 1
                                    : attempts_without_progress + 1;
    std::this_thread::sleep_for(
        std::chrono::duration<double>(FailoverBackoffSeconds(
            options.failover, attempts_without_progress, jitter(rng))));
    stream_config = internal::FailoverConfig(config, run.ledger);
    resend = run.ledger.Reconnect();
  }
}

}  // namespace tof::client
