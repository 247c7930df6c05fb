// The contract of one stream, stamped onto both runners (RunReconstructStream
// and a single stream of RunReconstructStreamsAsync) against an in-process
// fake Reconstruction service on a loopback port: ordering, per-frame
// errors, stream errors, the in-flight window, pacing, stop, source errors
// and latency bookkeeping.

#include "tof/client/stream_runner.h"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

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
    return GetParam().run(
        *stub_, tof::v1::StreamConfig(), source, sink, options);
  }
};

INSTANTIATE_TEST_SUITE_P(Runners,
                         StreamRunnerTest,
                         ::testing::Values(Runner{"Sync",
                                                  &RunReconstructStream},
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
  ASSERT_EQ(r.servers.size(), 1u);

  // Calls per server over the streams, in the text and JSON reports.
  StreamRunReport moved;
  moved.servers = {"ipv4:10.0.0.2:50051", r.servers[0]};
  const LoadReport two = AggregateLoad(info, {r, moved}, {}, 1.0, 0.0);
  ASSERT_EQ(two.calls_by_server.size(), 2u);
  EXPECT_EQ(two.calls_by_server.at(r.servers[0]), 2u);
  EXPECT_EQ(two.calls_by_server.at("ipv4:10.0.0.2:50051"), 1u);
  EXPECT_NE(LoadReportToText(two).find("servers ipv4:10.0.0.2:50051=1 "),
            std::string::npos)
      << LoadReportToText(two);
  EXPECT_NE(LoadReportToJson(two).find("\"ipv4:10.0.0.2:50051\": 1"),
            std::string::npos);
}

// A server that goes away twice mid-stream with frames unanswered: the
// runner reconnects, re-sends exactly those frames, pins the calibration
// version, and every result reaches the sink once, in order.
TEST_P(StreamRunnerTest, FailoverResendsUnansweredFramesAndDeliversEachOnce) {
  service_.drop_streams = 2;
  service_.drop_after_reads = 10;
  service_.drop_unanswered = 3;
  StreamRunOptions options;
  options.max_in_flight = 4;
  options.failover.max_reconnects = 5;
  options.failover.initial_backoff_s = 0.001;
  std::vector<std::uint64_t> order;
  tof::v1::StreamConfig config;
  config.set_calibration_id("cam");
  const StreamRunReport r = GetParam().run(
      *stub_,
      config,
      Frames(40),
      [&](std::uint64_t index, const tof::v1::DepthResult& result, double) {
        EXPECT_EQ(result.frame_id(), 100 + index);
        order.push_back(index);
      },
      options);
  EXPECT_TRUE(r.final_status.ok()) << r.final_status.error_message();
  ASSERT_EQ(order.size(), 40u);
  for (std::uint64_t i = 0; i < 40; ++i) EXPECT_EQ(order[i], i);
  EXPECT_EQ(r.sent, 40u);
  EXPECT_EQ(r.received, 40u);
  EXPECT_EQ(r.frames_lost, 0u);
  EXPECT_EQ(r.reconnects, 2u);
  // One server per call that answered (here the same one, three times).
  ASSERT_EQ(r.servers.size(), 3u);
  EXPECT_EQ(r.servers[0].rfind("ipv4:127.0.0.1:", 0), 0u) << r.servers[0];
  EXPECT_EQ(r.servers[2], r.servers[0]);
  // The three frames each dropped stream read but did not answer, and any
  // the window let out that it never read.
  EXPECT_GE(r.frames_resent, 6u);
  EXPECT_LE(r.frames_resent, 8u);
  EXPECT_EQ(r.duplicates, 0u);
  EXPECT_EQ(r.calibration_mismatches, 0u);
  EXPECT_TRUE(r.errors_by_status.empty());
  // Each new stream asked for the version the first results named.
  const std::vector<tof::v1::StreamConfig> configs = service_.configs();
  ASSERT_EQ(configs.size(), 3u);
  EXPECT_EQ(configs[0].calibration_version(), 0u);
  EXPECT_EQ(configs[1].calibration_version(), 7u);
  EXPECT_EQ(configs[2].calibration_version(), 7u);
  // The second stream started with the first one's three unanswered frames.
  const std::vector<std::uint64_t> read = service_.frames_read();
  ASSERT_GE(read.size(), 13u);
  EXPECT_EQ(read[10], 107u);
  EXPECT_EQ(read[11], 108u);
  EXPECT_EQ(read[12], 109u);
}

TEST_P(StreamRunnerTest,
       FailoverGivesUpWhenItsReconnectsAreSpentAndCountsTheLoss) {
  service_.drop_streams = 100;
  service_.drop_after_reads = 5;
  service_.drop_unanswered = 2;
  StreamRunOptions options;
  options.max_in_flight = 4;
  options.failover.max_reconnects = 3;
  options.failover.initial_backoff_s = 0.001;
  const StreamRunReport r =
      GetParam().run(*stub_, {}, Frames(100), nullptr, options);
  EXPECT_EQ(r.final_status.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(r.reconnects, 3u);
  EXPECT_GT(r.frames_lost, 0u);
  EXPECT_EQ(r.frames_lost, r.sent - r.received);
  EXPECT_EQ(service_.streams.load(), 4);
}

TEST_P(StreamRunnerTest, NoFailoverWithoutReconnects) {
  service_.drop_streams = 1;
  service_.drop_after_reads = 5;
  service_.drop_unanswered = 2;
  const StreamRunReport r = Run(Frames(20), nullptr, {});
  EXPECT_EQ(r.final_status.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(r.reconnects, 0u);
  EXPECT_EQ(service_.streams.load(), 1);
}

TEST(FailoverPolicy, RetryableStatusesAndBackoff) {
  EXPECT_TRUE(
      IsFailoverStatus(grpc::Status(grpc::StatusCode::UNAVAILABLE, "")));
  EXPECT_TRUE(IsFailoverStatus(grpc::Status(grpc::StatusCode::CANCELLED, "")));
  EXPECT_TRUE(
      IsFailoverStatus(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, "")));
  EXPECT_FALSE(
      IsFailoverStatus(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "")));
  EXPECT_FALSE(
      IsFailoverStatus(grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "")));
  EXPECT_FALSE(IsFailoverStatus(grpc::Status::OK));
  FailoverOptions o;
  o.initial_backoff_s = 0.1;
  o.max_backoff_s = 1.0;
  EXPECT_DOUBLE_EQ(FailoverBackoffSeconds(o, 1, 1.0), 0.1);
  EXPECT_DOUBLE_EQ(FailoverBackoffSeconds(o, 2, 1.0), 0.2);
  EXPECT_DOUBLE_EQ(FailoverBackoffSeconds(o, 3, 0.0), 0.2);  // jitter halves
  EXPECT_DOUBLE_EQ(FailoverBackoffSeconds(o, 10, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(FailoverBackoffSeconds(o, 1000, 1.0), 1.0);
}

TEST_P(StreamRunnerTest, WindowLimitsFramesInFlight) {
  service_.delay = std::chrono::milliseconds(2);
  std::atomic<std::uint64_t> sent_by_source{0};
  std::atomic<std::uint64_t> answered{0};
  std::atomic<std::uint64_t> worst{0};
  FrameSource source = [&](std::uint64_t i,
                           tof::v1::RawFrame* f) -> StatusOr<bool> {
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
  FrameSource source = [&](std::uint64_t i,
                           tof::v1::RawFrame* f) -> StatusOr<bool> {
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
  FrameSource source = [](std::uint64_t i,
                          tof::v1::RawFrame* f) -> StatusOr<bool> {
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
