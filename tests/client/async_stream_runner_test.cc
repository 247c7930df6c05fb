// RunReconstructStreamsAsync against an in-process fake Reconstruction
// service on a loopback port, where it differs from one stream
// (stream_runner_test.cc runs the single-stream contract on both runners):
// several streams at once, ordering, the exact window, the stop flag while
// idle, a source error in one stream, a refused config, the deadline and
// pacing per stream.

#include "tof/client/async_stream_runner.h"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "client/fake_reconstruction.h"

namespace tof::client {
namespace {

using Clock = std::chrono::steady_clock;

class AsyncStreamRunnerTest : public FakeServerTest {
 protected:
  // `streams` sources of `count` frames each (ids 100, 101, ...).
  static std::vector<RequestSource> Sources(int streams, std::uint64_t count) {
    return std::vector<RequestSource>(streams,
                                      RequestsFromFrames(Frames(count)));
  }

  std::vector<StreamRunReport> Run(std::span<const RequestSource> sources,
                                   std::span<const ResultSink> sinks,
                                   const StreamRunOptions& options,
                                   const tof::v1::StreamConfig& config = {}) {
    return RunReconstructStreamsAsync(*stub_, config, sources, sinks, options);
  }

  // One stream of endless frames; `stop` is raised 100 ms after its source
  // has produced `frames` + `held` frames, while the stream is idle (`held`:
  // frames produced and waiting for their slot, which a stop drops unsent).
  // Expects exactly `frames` frames sent and answered and a clean end; a
  // runner that never notices the stop ends at the deadline (30 s) instead
  // of hanging.
  void ExpectStopEndsSendingAfter(StreamRunOptions options,
                                  int frames,
                                  int held = 0) {
    std::atomic<bool> stop{false};
    std::atomic<int> produced{0};
    const std::vector<RequestSource> sources{RequestsFromFrames(
        [&](std::uint64_t i, tof::v1::RawFrame* f) -> StatusOr<bool> {
          ++produced;
          f->set_frame_id(i);
          return true;
        })};
    options.stop = &stop;
    options.deadline_s = 30;
    std::thread stopper([&] {
      while (produced.load() < frames + held) std::this_thread::yield();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      stop = true;
    });
    const std::vector<StreamRunReport> reports = Run(sources, {}, options);
    stopper.join();
    ASSERT_EQ(reports.size(), 1u);
    const StreamRunReport& r = reports[0];
    EXPECT_TRUE(r.final_status.ok()) << r.final_status.error_message();
    EXPECT_EQ(produced.load(), frames + held);
    EXPECT_EQ(r.sent, static_cast<std::uint64_t>(frames));
    EXPECT_EQ(r.received, static_cast<std::uint64_t>(frames));
  }
};

// Each stream rewrites one request of its own in place, as tof-loadgen does
// with its prerendered frames.
TEST_F(AsyncStreamRunnerTest, SeveralStreamsAnswerEveryFrameInOrder) {
  constexpr int kStreams = 4;
  constexpr std::uint64_t kFrames = 50;
  service_.delay = std::chrono::milliseconds(1);
  std::vector<tof::v1::ReconstructRequest> requests(kStreams);
  std::vector<std::vector<std::uint64_t>> order(kStreams);
  std::vector<RequestSource> sources;
  std::vector<ResultSink> sinks;
  for (int s = 0; s < kStreams; ++s) {
    sources.push_back(
        [&,
         s](std::uint64_t i) -> StatusOr<const tof::v1::ReconstructRequest*> {
          if (i >= kFrames) return nullptr;
          requests[s].mutable_frame()->set_frame_id(1000 * s + i);
          return &requests[s];
        });
    sinks.push_back([&, s](std::uint64_t index,
                           const tof::v1::DepthResult& result,
                           double latency_s) {
      EXPECT_EQ(result.frame_id(), 1000 * s + index);
      EXPECT_GT(latency_s, 0.0);
      order[s].push_back(index);
    });
  }
  const std::vector<StreamRunReport> reports = Run(sources, sinks, {});
  ASSERT_EQ(reports.size(), static_cast<std::size_t>(kStreams));
  EXPECT_EQ(service_.streams.load(), kStreams);
  EXPECT_EQ(service_.max_open.load(), kStreams);  // all at once
  EXPECT_TRUE(service_.saw_config_first);
  for (int s = 0; s < kStreams; ++s) {
    const StreamRunReport& r = reports[s];
    EXPECT_TRUE(r.final_status.ok()) << r.final_status.error_message();
    EXPECT_EQ(r.sent, kFrames);
    EXPECT_EQ(r.received, kFrames);
    EXPECT_EQ(r.ok, kFrames);
    EXPECT_EQ(r.out_of_order, 0u);
    EXPECT_TRUE(r.errors_by_status.empty());
    EXPECT_GT(r.elapsed_s, 0.0);
    ASSERT_EQ(order[s].size(), kFrames);
    for (std::uint64_t i = 0; i < kFrames; ++i) EXPECT_EQ(order[s][i], i);
  }
}

// The source of frame i is asked only when the frame can go out, so
// (i + 1) - answered is the number in flight right after it is sent.
TEST_F(AsyncStreamRunnerTest, WindowIsNeverExceeded) {
  constexpr int kStreams = 3;
  constexpr std::uint32_t kWindow = 3;
  service_.delay = std::chrono::milliseconds(10);
  std::vector<std::uint64_t> answered(kStreams, 0);
  std::vector<std::uint64_t> worst(kStreams, 0);
  std::vector<RequestSource> sources;
  std::vector<ResultSink> sinks;
  for (int s = 0; s < kStreams; ++s) {
    sources.push_back(RequestsFromFrames(
        [&, s](std::uint64_t i, tof::v1::RawFrame* f) -> StatusOr<bool> {
          if (i >= 20) return false;
          worst[s] = std::max(worst[s], i + 1 - answered[s]);
          f->set_frame_id(i);
          return true;
        }));
    sinks.push_back([&, s](std::uint64_t, const tof::v1::DepthResult&, double) {
      ++answered[s];
    });
  }
  StreamRunOptions options;
  options.max_in_flight = kWindow;
  const std::vector<StreamRunReport> reports = Run(sources, sinks, options);
  for (int s = 0; s < kStreams; ++s) {
    EXPECT_TRUE(reports[s].final_status.ok());
    EXPECT_EQ(reports[s].received, 20u);
    EXPECT_EQ(worst[s], kWindow);  // filled, never exceeded
  }
}

// The server answers only after the half-close, so with a full window the
// stream is idle until the stop flag is noticed.
TEST_F(AsyncStreamRunnerTest, StopEndsSendingWhileWaitingForTheWindow) {
  service_.hold_results = true;
  StreamRunOptions options;
  options.max_in_flight = 2;
  ExpectStopEndsSendingAfter(options, 2);
}

// Frame 1 is due 100 s after frame 0: only the stop can end the wait
// before the deadline.
// Frame 0 goes out at once; frame 1 is produced and waits 100 s for its
// slot, and the stop ends the stream without it.
TEST_F(AsyncStreamRunnerTest, StopEndsSendingWhileWaitingForTheSchedule) {
  StreamRunOptions options;
  options.rate_hz = 0.01;
  ExpectStopEndsSendingAfter(options, 1, /*held=*/1);
}

TEST_F(AsyncStreamRunnerTest, SourceErrorStopsOnlyItsStream) {
  const std::vector<RequestSource> sources{
      RequestsFromFrames(Frames(10)),
      RequestsFromFrames(
          [](std::uint64_t i, tof::v1::RawFrame* f) -> StatusOr<bool> {
            if (i == 3) return InvalidArgument("disk on fire");
            f->set_frame_id(i);
            return true;
          })};
  const std::vector<StreamRunReport> reports = Run(sources, {}, {});
  EXPECT_TRUE(reports[0].source_status.ok());
  EXPECT_EQ(reports[0].received, 10u);
  EXPECT_TRUE(reports[1].final_status.ok());
  EXPECT_EQ(reports[1].sent, 3u);
  EXPECT_EQ(reports[1].received, 3u);
  EXPECT_FALSE(reports[1].source_status.ok());
  EXPECT_NE(reports[1].source_status.message().find("disk on fire"),
            std::string::npos);
}

TEST_F(AsyncStreamRunnerTest, RefusedConfigFailsEveryStream) {
  tof::v1::StreamConfig config;
  config.set_calibration_id(FakeReconstruction::kUnknownCalibration);
  const auto sources = Sources(2, 5);
  const std::vector<StreamRunReport> reports = Run(sources, {}, {}, config);
  for (const StreamRunReport& r : reports) {
    EXPECT_EQ(r.final_status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(r.received, 0u);
    ASSERT_EQ(r.errors_by_status.count("stream:INVALID_ARGUMENT"), 1u);
    EXPECT_EQ(r.errors_by_status.at("stream:INVALID_ARGUMENT"), 1u);
  }
}

TEST_F(AsyncStreamRunnerTest, DeadlineEndsAStreamTheServerNeverAnswers) {
  service_.hang = true;
  StreamRunOptions options;
  options.deadline_s = 0.3;
  const auto sources = Sources(2, 3);
  const std::vector<StreamRunReport> reports = Run(sources, {}, options);
  for (const StreamRunReport& r : reports) {
    EXPECT_EQ(r.final_status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
    EXPECT_EQ(r.sent, 3u);
    EXPECT_EQ(r.received, 0u);
    EXPECT_EQ(r.errors_by_status.at("stream:DEADLINE_EXCEEDED"), 1u);
  }
}

// Frame i goes out no earlier than t_0 + i / rate_hz, t_0 no earlier than
// the call: its result cannot come back before.
TEST_F(AsyncStreamRunnerTest, RatePacesEachStreamOnItsSchedule) {
  constexpr int kStreams = 2;
  constexpr std::uint64_t kFrames = 20;
  constexpr double kRateHz = 100;
  std::vector<RequestSource> sources;
  std::vector<ResultSink> sinks;
  std::vector<std::vector<double>> answered_s(kStreams);
  const Clock::time_point start = Clock::now();
  for (int s = 0; s < kStreams; ++s) {
    sources.push_back(RequestsFromFrames(
        [](std::uint64_t i, tof::v1::RawFrame* f) -> StatusOr<bool> {
          if (i >= kFrames) return false;
          f->set_frame_id(i);
          return true;
        }));
    sinks.push_back([&, s](std::uint64_t, const tof::v1::DepthResult&, double) {
      answered_s[s].push_back(
          std::chrono::duration<double>(Clock::now() - start).count());
    });
  }
  StreamRunOptions options;
  options.rate_hz = kRateHz;
  const std::vector<StreamRunReport> reports = Run(sources, sinks, options);
  for (int s = 0; s < kStreams; ++s) {
    EXPECT_TRUE(reports[s].final_status.ok());
    EXPECT_EQ(reports[s].received, kFrames);
    ASSERT_EQ(answered_s[s].size(), kFrames);
    for (std::uint64_t i = 0; i < kFrames; ++i) {
      EXPECT_GE(answered_s[s][i], i / kRateHz)
          << "stream " << s << " frame " << i;
    }
  }
}

// The stream half-closes once its last frame has gone out: the source's end
// is known without waiting for the slot of a frame that does not exist.
TEST_F(AsyncStreamRunnerTest, PacedStreamEndsWithItsLastFrame) {
  constexpr std::uint64_t kFrames = 3;
  constexpr double kRateHz = 2;  // frames at 0, 0.5 and 1.0 s
  const std::vector<RequestSource> sources = Sources(1, kFrames);
  StreamRunOptions options;
  options.rate_hz = kRateHz;
  const Clock::time_point start = Clock::now();
  const std::vector<StreamRunReport> reports = Run(sources, {}, options);
  const double took_s =
      std::chrono::duration<double>(Clock::now() - start).count();
  ASSERT_EQ(reports.size(), 1u);
  EXPECT_TRUE(reports[0].final_status.ok());
  EXPECT_EQ(reports[0].received, kFrames);
  EXPECT_GE(took_s, (kFrames - 1) / kRateHz);
  // Measured where it happens, so a loaded machine's slow start does not
  // count: a half-close one period late would come >= 0.5 s after the last
  // frame.
  EXPECT_LT(service_.seconds_from_last_frame_to_half_close(), 0.5 / 2)
      << "half-closed a period late";
}

TEST_F(AsyncStreamRunnerTest, NoStreamsIsANoOp) {
  EXPECT_TRUE(Run({}, {}, {}).empty());
}

}  // namespace
}  // namespace tof::client
