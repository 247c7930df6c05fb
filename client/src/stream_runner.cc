#include "tof/client/stream_runner.h"

#include "tof/wire/enums.h"

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include "tof/client/channel.h"

namespace tof::client {
namespace {

using Clock = std::chrono::steady_clock;

struct InFlight {
  std::uint64_t index;
  std::uint64_t frame_id;
  Clock::time_point sent_at;
};

}  // namespace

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
  StreamRunReport report;
  grpc::ClientContext context;
  SetDeadline(options.deadline_s, &context);
  std::unique_ptr<grpc::ClientReaderWriterInterface<tof::v1::ReconstructRequest,
                                                    tof::v1::DepthResult>>
      stream = stub.Reconstruct(&context);

  std::mutex mutex;
  std::condition_variable window_open;
  std::deque<InFlight> in_flight;
  bool reader_done = false;
  Clock::time_point first_send{};
  std::uint64_t sent = 0;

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
        report.source_status = more.status();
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
        if (options.max_in_flight > 0) {
          window_open.wait(lock, [&] {
            return reader_done || in_flight.size() < options.max_in_flight;
          });
        }
        if (reader_done) break;
        const Clock::time_point now = Clock::now();
        if (sent == 0) first_send = now;
        in_flight.push_back({i, frame->frame_id(), now});
        ++sent;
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
  Clock::time_point last_result{};
  while (stream->Read(&result)) {
    InFlight entry{};
    bool expected = false;
    {
      std::lock_guard lock(mutex);
      if (!in_flight.empty()) {
        entry = in_flight.front();
        in_flight.pop_front();
        expected = true;
      }
    }
    window_open.notify_one();
    last_result = Clock::now();
    ++report.received;
    if (!expected || result.frame_id() != entry.frame_id) {
      ++report.out_of_order;
    }
    if (result.status_code() == 0) {
      ++report.ok;
    } else {
      ++report.errors_by_status[RpcCodeName(result.status_code())];
    }
    const double latency_s =
        expected ? std::chrono::duration<double>(last_result - entry.sent_at)
                       .count()
                 : 0.0;
    if (sink) sink(expected ? entry.index : report.received - 1, result,
                   latency_s);
  }
  {
    std::lock_guard lock(mutex);
    reader_done = true;
  }
  window_open.notify_all();
  // Read() returned false: the call is over, so a Write still pending in
  // the writer fails and the thread ends.
  writer.join();
  report.final_status = stream->Finish();
  report.sent = sent;
  if (!report.final_status.ok()) {
    ++report.errors_by_status["stream:" +
                              RpcCodeName(report.final_status.error_code())];
  }
  if (report.received > 0) {
    report.elapsed_s =
        std::chrono::duration<double>(last_result - first_send).count();
  }
  return report;
}

}  // namespace tof::client
