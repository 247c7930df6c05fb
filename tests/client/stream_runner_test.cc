// RunReconstructStream against an in-process fake Reconstruction service on
// a loopback port: ordering, per-frame errors, stream errors, the in-flight
// window and latency bookkeeping.

#include "tof/client/stream_runner.h"

#include <atomic>
#include <chrono>
#include <thread>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "tof/client/load_report.h"

namespace tof::client {
namespace {

// Echoes one result per frame. Frames whose id is divisible by
// `fail_every` get a per-frame INVALID_ARGUMENT; a frame with id
// `abort_at` ends the stream with RESOURCE_EXHAUSTED. Records the largest
// number of frames read but not yet answered (as seen by the server, with
// a small delay per frame so that a window would fill).
class FakeReconstruction final : public tof::v1::Reconstruction::Service {
 public:
  std::uint64_t fail_every = 0;
  std::uint64_t abort_at = ~std::uint64_t{0};
  std::chrono::milliseconds delay{0};
  std::atomic<int> streams{0};
  std::atomic<bool> saw_config_first{true};

  grpc::Status Reconstruct(
      grpc::ServerContext*,
      grpc::ServerReaderWriter<tof::v1::DepthResult,
                               tof::v1::ReconstructRequest>* stream) override {
    ++streams;
    tof::v1::ReconstructRequest request;
    if (!stream->Read(&request) || !request.has_config()) {
      saw_config_first = false;
      return {grpc::StatusCode::INVALID_ARGUMENT, "config first"};
    }
    while (stream->Read(&request)) {
      if (!request.has_frame()) {
        return {grpc::StatusCode::INVALID_ARGUMENT, "second config"};
      }
      const auto id = request.frame().frame_id();
      if (id == abort_at) {
        return {grpc::StatusCode::RESOURCE_EXHAUSTED, "too much"};
      }
      std::this_thread::sleep_for(delay);
      tof::v1::DepthResult result;
      result.set_frame_id(id);
      if (fail_every > 0 && id % fail_every == 0) {
        result.set_status_code(grpc::StatusCode::INVALID_ARGUMENT);
        result.set_error_message("bad frame");
      }
      stream->Write(result);
    }
    return grpc::Status::OK;
  }
};

class StreamRunnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(),
                             &port_);
    builder.RegisterService(&service_);
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    ASSERT_GT(port_, 0);
    channel_ = grpc::CreateChannel("127.0.0.1:" + std::to_string(port_),
                                   grpc::InsecureChannelCredentials());
    stub_ = tof::v1::Reconstruction::NewStub(channel_);
  }
  void TearDown() override { server_->Shutdown(); }

  static FrameSource Frames(std::uint64_t count) {
    return [count](std::uint64_t i, tof::v1::RawFrame* f) -> StatusOr<bool> {
      if (i >= count) return false;
      f->set_frame_id(100 + i);
      return true;
    };
  }

  FakeReconstruction service_;
  int port_ = 0;
  std::unique_ptr<grpc::Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<tof::v1::Reconstruction::Stub> stub_;
};

TEST_F(StreamRunnerTest, AllFramesAnsweredInOrder) {
  std::vector<std::uint64_t> order;
  std::vector<double> latencies;
  StreamRunReport r = RunReconstructStream(
      *stub_, tof::v1::StreamConfig(), Frames(50),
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

TEST_F(StreamRunnerTest, CountsPerFrameErrorsByStatus) {
  service_.fail_every = 10;  // ids 100, 110, 120, ...
  StreamRunReport r = RunReconstructStream(*stub_, tof::v1::StreamConfig(),
                                           Frames(35), nullptr, {});
  EXPECT_TRUE(r.final_status.ok());
  EXPECT_EQ(r.received, 35u);
  EXPECT_EQ(r.ok, 31u);
  ASSERT_EQ(r.errors_by_status.count("INVALID_ARGUMENT"), 1u);
  EXPECT_EQ(r.errors_by_status.at("INVALID_ARGUMENT"), 4u);
}

TEST_F(StreamRunnerTest, StreamFailureCountsLostFrames) {
  service_.abort_at = 100 + 20;
  service_.delay = std::chrono::milliseconds(1);
  StreamRunOptions options;
  options.max_in_flight = 4;
  StreamRunReport r = RunReconstructStream(*stub_, tof::v1::StreamConfig(),
                                           Frames(200), nullptr, options);
  EXPECT_EQ(r.final_status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(r.received, 20u);
  EXPECT_GT(r.sent, r.received);
  EXPECT_LE(r.sent, 20u + 4u + 1u);  // the window bounds what was in flight
  EXPECT_EQ(r.errors_by_status.at("stream:RESOURCE_EXHAUSTED"), 1u);

  LoadRunInfo info;
  info.macro_pixels_per_frame = 1024;
  const LoadReport load = AggregateLoad(info, {r}, {0.1, 0.2}, 2.0);
  EXPECT_EQ(load.lost, r.sent - 20u);
  EXPECT_EQ(load.failed_streams, 1);
  EXPECT_DOUBLE_EQ(load.frames_per_s, 10.0);
  EXPECT_DOUBLE_EQ(load.macro_pixels_per_s, 10240.0);
}

TEST_F(StreamRunnerTest, WindowLimitsFramesInFlight) {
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
  StreamRunReport r = RunReconstructStream(
      *stub_, tof::v1::StreamConfig(), source,
      [&](std::uint64_t, const tof::v1::DepthResult&, double) { ++answered; },
      options);
  EXPECT_TRUE(r.final_status.ok());
  EXPECT_EQ(r.received, 40u);
  EXPECT_LE(worst.load(), 4u);
}

TEST_F(StreamRunnerTest, RatePacesTheSchedule) {
  StreamRunOptions options;
  options.rate_hz = 100;  // 20 frames -> 0.19 s schedule
  const auto start = std::chrono::steady_clock::now();
  StreamRunReport r = RunReconstructStream(*stub_, tof::v1::StreamConfig(),
                                           Frames(20), nullptr, options);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  EXPECT_TRUE(r.final_status.ok());
  EXPECT_EQ(r.received, 20u);
  EXPECT_GE(elapsed, 0.18);
}

TEST_F(StreamRunnerTest, StopFlagEndsSendingEarly) {
  std::atomic<bool> stop{false};
  StreamRunOptions options;
  options.stop = &stop;
  FrameSource source = [&](std::uint64_t i, tof::v1::RawFrame* f)
      -> StatusOr<bool> {
    if (i == 7) stop = true;
    f->set_frame_id(i);
    return true;
  };
  StreamRunReport r = RunReconstructStream(*stub_, tof::v1::StreamConfig(),
                                           source, nullptr, options);
  EXPECT_TRUE(r.final_status.ok());
  EXPECT_EQ(r.sent, 7u);
  EXPECT_EQ(r.received, 7u);
}

TEST_F(StreamRunnerTest, SourceErrorIsReported) {
  FrameSource source = [](std::uint64_t i, tof::v1::RawFrame* f)
      -> StatusOr<bool> {
    if (i == 3) return InvalidArgument("disk on fire");
    f->set_frame_id(i);
    return true;
  };
  StreamRunReport r = RunReconstructStream(*stub_, tof::v1::StreamConfig(),
                                           source, nullptr, {});
  EXPECT_EQ(r.sent, 3u);
  EXPECT_EQ(r.received, 3u);
  EXPECT_FALSE(r.source_status.ok());
  EXPECT_NE(r.source_status.message().find("disk on fire"), std::string::npos);
}

TEST_F(StreamRunnerTest, UnreachableServerFailsTheStream) {
  server_->Shutdown();
  StreamRunOptions options;
  options.deadline_s = 5;
  StreamRunReport r = RunReconstructStream(*stub_, tof::v1::StreamConfig(),
                                           Frames(5), nullptr, options);
  EXPECT_FALSE(r.final_status.ok());
  EXPECT_EQ(r.received, 0u);
}

}  // namespace
}  // namespace tof::client
