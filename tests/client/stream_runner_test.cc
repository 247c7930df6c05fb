// The contract of one stream, stamped onto both runners (RunReconstructStream
// and a single stream of RunReconstructStreamsAsync) against an in-process
// fake Reconstruction service on a loopback port: ordering, per-frame
// errors, stream errors, the in-flight window, pacing, stop, source errors
// and latency bookkeeping.

#include "tof/client/stream_runner.h"

#include <atomic>
#include <chrono>
#include <thread>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "client/fake_reconstruction.h"
#include "tof/client/async_stream_runner.h"
#include "tof/client/load_report.h"

namespace tof::client {
namespace {

struct Runner {
  const char* name;
  StreamRunReport (*run)(tof::v1::Reconstruction::StubInterface& stub,
                         const tof::v1::StreamConfig& config,
                         const FrameSource& source,
                         const ResultSink& sink,
                         const StreamRunOptions& options);
};

StreamRunReport RunOneStreamAsync(tof::v1::Reconstruction::StubInterface& stub,
                                  const tof::v1::StreamConfig& config,
                                  const FrameSource& source,
                                  const ResultSink& sink,
                                  const StreamRunOptions& options) {
  const RequestSource sources[] = {RequestsFromFrames(source)};
  const ResultSink sinks[] = {sink};
  return RunReconstructStreamsAsync(stub, config, sources, sinks, options)
      .at(0);
}

class StreamRunnerTest : public FakeServerTest,
                         public ::testing::WithParamInterface<Runner> {
 protected:
  StreamRunReport Run(const FrameSource& source,
                      const ResultSink& sink,
                      const StreamRunOptions& options) {
    return GetParam().run(*stub_, tof::v1::StreamConfig(), source, sink,
                          options);
  }
};

INSTANTIATE_TEST_SUITE_P(
    Runners,
    StreamRunnerTest,
    ::testing::Values(Runner{"Sync", &RunReconstructStream},
                      Runner{"Async", &RunOneStreamAsync}),
    [](const ::testing::TestParamInfo<Runner>& info) {
      return std::string(info.param.name);
    });

TEST_P(StreamRunnerTest, AllFramesAnsweredInOrder) {
  std::vector<std::uint64_t> order;
  std::vector<double> latencies;
  StreamRunReport r = Run(
      Frames(50),
      [&](std::uint64_t index, const tof::v1::DepthResult& result, double l) {
        EXPECT_EQ(result.frame_id(), 100 + index);
        order.push_back(index);
        latencies.push_back(l);
      },
      {});
  EXPECT_TRUE(r.final_status.ok()) << r.final_status.error_message();
  EXPECT_TRUE(service_.saw_config_first);
  EXPECT_EQ(r.sent, 50u);
  EXPECT_EQ(r.received, 50u);
  EXPECT_EQ(r.ok, 50u);
  EXPECT_EQ(r.out_of_order, 0u);
  EXPECT_TRUE(r.errors_by_status.empty());
  ASSERT_EQ(order.size(), 50u);
  for (std::uint64_t i = 0; i < 50; ++i) EXPECT_EQ(order[i], i);
  for (double l : latencies) {
    EXPECT_GT(l, 0.0);
    EXPECT_LT(l, 10.0);
  }
}

TEST_P(StreamRunnerTest, CountsPerFrameErrorsByStatus) {
  service_.fail_every = 10;  // ids 100, 110, 120, ...
  StreamRunReport r = Run(Frames(35), nullptr, {});
  EXPECT_TRUE(r.final_status.ok());
  EXPECT_EQ(r.received, 35u);
  EXPECT_EQ(r.ok, 31u);
  ASSERT_EQ(r.errors_by_status.count("INVALID_ARGUMENT"), 1u);
  EXPECT_EQ(r.errors_by_status.at("INVALID_ARGUMENT"), 4u);
}

TEST_P(StreamRunnerTest, StreamFailureCountsLostFrames) {
  service_.abort_at = 100 + 20;
  service_.delay = std::chrono::milliseconds(1);
  StreamRunOptions options;
  options.max_in_flight = 4;
  StreamRunReport r = Run(Frames(200), nullptr, options);
  EXPECT_EQ(r.final_status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(r.received, 20u);
  EXPECT_GT(r.sent, r.received);
  EXPECT_LE(r.sent, 20u + 4u + 1u);  // the window bounds what was in flight
  EXPECT_EQ(r.errors_by_status.at("stream:RESOURCE_EXHAUSTED"), 1u);

  LoadRunInfo info;
  info.macro_pixels_per_frame = 1024;
  const LoadReport load = AggregateLoad(info, {r}, {0.1, 0.2}, 2.0, 0.5);
  EXPECT_EQ(load.lost, r.sent - 20u);
  EXPECT_EQ(load.failed_streams, 1);
  EXPECT_DOUBLE_EQ(load.frames_per_s, 10.0);
  EXPECT_DOUBLE_EQ(load.macro_pixels_per_s, 10240.0);
  EXPECT_DOUBLE_EQ(load.cpu_s, 0.5);
  EXPECT_DOUBLE_EQ(load.cpu_ms_per_frame, 25.0);  // 0.5 s over 20 results
}

TEST_P(StreamRunnerTest, WindowLimitsFramesInFlight) {
  service_.delay = std::chrono::milliseconds(2);
  std::atomic<std::uint64_t> sent_by_source{0};
  std::atomic<std::uint64_t> answered{0};
  std::atomic<std::uint64_t> worst{0};
  FrameSource source = [&](std::uint64_t i, tof::v1::RawFrame* f)
      -> StatusOr<bool> {
    if (i >= 40) return false;
    // Frame i is produced only after the window allows frame i - 1 out, so
    // i - answered bounds the in-flight count from above by one.
    const std::uint64_t in_flight = i - answered.load();
    std::uint64_t prev = worst.load();
    while (in_flight > prev && !worst.compare_exchange_weak(prev, in_flight)) {
    }
    f->set_frame_id(i);
    ++sent_by_source;
    return true;
  };
  StreamRunOptions options;
  options.max_in_flight = 3;
  StreamRunReport r = Run(
      source,
      [&](std::uint64_t, const tof::v1::DepthResult&, double) { ++answered; },
      options);
  EXPECT_TRUE(r.final_status.ok());
  EXPECT_EQ(r.received, 40u);
  EXPECT_LE(worst.load(), 4u);
}

TEST_P(StreamRunnerTest, RatePacesTheSchedule) {
  StreamRunOptions options;
  options.rate_hz = 100;  // 20 frames -> 0.19 s schedule
  const auto start = std::chrono::steady_clock::now();
  StreamRunReport r = Run(Frames(20), nullptr, options);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  EXPECT_TRUE(r.final_status.ok());
  EXPECT_EQ(r.received, 20u);
  EXPECT_GE(elapsed, 0.18);
}

TEST_P(StreamRunnerTest, StopFlagEndsSendingEarly) {
  std::atomic<bool> stop{false};
  StreamRunOptions options;
  options.stop = &stop;
  FrameSource source = [&](std::uint64_t i, tof::v1::RawFrame* f)
      -> StatusOr<bool> {
    if (i == 7) stop = true;
    f->set_frame_id(i);
    return true;
  };
  StreamRunReport r = Run(source, nullptr, options);
  EXPECT_TRUE(r.final_status.ok());
  EXPECT_EQ(r.sent, 7u);
  EXPECT_EQ(r.received, 7u);
}

TEST_P(StreamRunnerTest, SourceErrorIsReported) {
  FrameSource source = [](std::uint64_t i, tof::v1::RawFrame* f)
      -> StatusOr<bool> {
    if (i == 3) return InvalidArgument("disk on fire");
    f->set_frame_id(i);
    return true;
  };
  StreamRunReport r = Run(source, nullptr, {});
  EXPECT_EQ(r.sent, 3u);
  EXPECT_EQ(r.received, 3u);
  EXPECT_FALSE(r.source_status.ok());
  EXPECT_NE(r.source_status.message().find("disk on fire"), std::string::npos);
}

TEST_P(StreamRunnerTest, UnreachableServerFailsTheStream) {
  server_->Shutdown();
  StreamRunOptions options;
  options.deadline_s = 5;
  StreamRunReport r = Run(Frames(5), nullptr, options);
  EXPECT_FALSE(r.final_status.ok());
  EXPECT_EQ(r.received, 0u);
}

}  // namespace
}  // namespace tof::client
