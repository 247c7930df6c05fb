#include "tof/client/stream_runner.h"

#include "tof/wire/enums.h"

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "stream_ledger.h"
#include "tof/client/channel.h"

namespace tof::client {

using internal::StreamLedger;
using Clock = StreamLedger::Clock;

std::string RpcCodeName(int code) {
  if (auto name = wire::GrpcCodeName(code)) return std::string(*name);
  return "CODE_" + std::to_string(code);
}

StreamRunReport RunReconstructStream(
    tof::v1::Reconstruction::StubInterface& stub,
    const tof::v1::StreamConfig& config,
    const FrameSource& source,
    const ResultSink& sink,
    const StreamRunOptions& options) {
  grpc::ClientContext context;
  SetDeadline(options.deadline_s, &context);
  std::unique_ptr<grpc::ClientReaderWriterInterface<tof::v1::ReconstructRequest,
                                                    tof::v1::DepthResult>>
      stream = stub.Reconstruct(&context);

  std::mutex mutex;
  std::condition_variable window_open;
  StreamLedger ledger;  // guarded by `mutex`
  bool reader_done = false;

  tof::v1::ReconstructRequest config_request;
  *config_request.mutable_config() = config;
  const bool config_written = stream->Write(config_request);

  std::thread writer([&] {
    if (!config_written) {
      stream->WritesDone();
      return;
    }
    tof::v1::ReconstructRequest request;
    const Clock::time_point start = Clock::now();
    for (std::uint64_t i = 0;; ++i) {
      if (options.stop != nullptr && options.stop->load()) break;
      tof::v1::RawFrame* frame = request.mutable_frame();
      StatusOr<bool> more = source(i, frame);
      if (!more.ok()) {
        std::lock_guard lock(mutex);
        ledger.SourceFailed(more.status());
        break;
      }
      if (!*more) break;
      if (options.rate_hz > 0) {
        const auto due =
            start + std::chrono::duration_cast<Clock::duration>(
                        std::chrono::duration<double>(i / options.rate_hz));
        std::this_thread::sleep_until(due);
      }
      // A stop raised while this frame was produced or awaited its slot.
      if (options.stop != nullptr && options.stop->load()) break;
      {
        std::unique_lock lock(mutex);
        window_open.wait(lock, [&] {
          return reader_done || !ledger.WindowFull(options.max_in_flight);
        });
        if (reader_done) break;
        ledger.Sent(i, frame->frame_id(), Clock::now());
      }
      if (!stream->Write(request)) {
        // The stream is broken; the frame never left. Its entry stays in
        // flight so that it counts as lost.
        break;
      }
    }
    stream->WritesDone();
  });

  tof::v1::DepthResult result;
  while (stream->Read(&result)) {
    StreamLedger::Answer answer;
    {
      std::lock_guard lock(mutex);
      answer = ledger.Received(result, Clock::now());
    }
    window_open.notify_one();
    if (sink) sink(answer.index, result, answer.latency_s);
  }
  {
    std::lock_guard lock(mutex);
    reader_done = true;
  }
  window_open.notify_all();
  // Read() returned false: the call is over, so a Write still pending in
  // the writer fails and the thread ends.
  writer.join();
  return ledger.Finish(stream->Finish());
}

}  // namespace tof::client
