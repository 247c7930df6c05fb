// How the server lets go of Reconstruct streams, in-process: the drain on
// Shutdown (every frame read is answered, then UNAVAILABLE "tof-server
// draining", or OK when the client had half-closed), streams that outlive
// the grace period, an idle server, and --max-connection-age-s.

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "grpc/health/v1/health.grpc.pb.h"
#include "service/server_fixture.h"
#include "service/slow_reader.h"

namespace tof::testing {
namespace {

constexpr int kRows = 16;
constexpr int kCols = 24;
constexpr char kDrainingPrefix[] = "tof-server draining";

using Stream =
    grpc::ClientReaderWriter<v1::ReconstructRequest, v1::DepthResult>;

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
      .count();
}

std::vector<std::uint64_t> Iota(std::int64_t n) {
  std::vector<std::uint64_t> ids;
  for (std::int64_t i = 0; i < n; ++i)
    ids.push_back(static_cast<std::uint64_t>(i));
  return ids;
}

class ServerShutdownTest : public InProcessServerTest {
 protected:
  void SetUp() override { Restart(TestOptions(dir_)); }

  // Opens a stream on channel_ and has one frame answered on it.
  std::unique_ptr<Stream> OpenServedStream(grpc::ClientContext* context) {
    std::unique_ptr<Stream> stream = stub_->Reconstruct(context);
    EXPECT_TRUE(stream->Write(ConfigRequest(MakeConfig(kRows, kCols))));
    EXPECT_TRUE(stream->Write(FrameRequest(MakeFrame(0, kRows, kCols))));
    v1::DepthResult r;
    EXPECT_TRUE(stream->Read(&r));
    EXPECT_EQ(r.status_code(), 0) << r.error_message();
    return stream;
  }
};

// The case: frames in flight when SIGTERM comes. The stream stops
// reading, every frame the server read is answered (in order), and then
// the stream ends UNAVAILABLE, so the client re-sends the rest elsewhere.
TEST_F(ServerShutdownTest,
       EveryFrameReadIsAnsweredThenTheStreamEndsUnavailable) {
  constexpr int kFrames = 40;
  SlowReader reader(server_->port(), kFrames);
  const std::int64_t read_before = WaitUntilReadsStall(*server_);
  ASSERT_GT(read_before, 0);
  ASSERT_GT(server_->metrics().frames_in_flight().Value(), 0);
  const auto start = std::chrono::steady_clock::now();
  std::thread stopper([&] { server_->Shutdown(std::chrono::seconds(20)); });
  // Shutdown marks health NOT_SERVING before it drains; reading only after
  // that makes the drain, not the client's reads, decide what is read.
  auto health = grpc::health::v1::Health::NewStub(channel_);
  ASSERT_TRUE(WaitFor([&] {
    grpc::ClientContext context;
    grpc::health::v1::HealthCheckResponse response;
    return !health->Check(&context, {}, &response).ok() ||
           response.status() != grpc::health::v1::HealthCheckResponse::SERVING;
  }));
  std::vector<std::uint64_t> ids;
  std::vector<int> codes;
  const grpc::Status status = reader.ReadAll(&ids, &codes);
  stopper.join();
  const std::int64_t read_total = server_->stats().frames_read.load();
  RecordProperty("frames_read_before_shutdown", static_cast<int>(read_before));
  RecordProperty("frames_read", static_cast<int>(read_total));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE)
      << status.error_message();
  EXPECT_EQ(status.error_message().rfind(kDrainingPrefix, 0), 0u)
      << status.error_message();
  EXPECT_EQ(ids, Iota(read_total));  // every frame read, once, in order
  for (int code : codes) EXPECT_EQ(code, 0);
  EXPECT_LT(read_total, kFrames);        // the rest were never read
  EXPECT_LT(SecondsSince(start), 10.0);  // the drain, not the grace, ended it
  EXPECT_EQ(server_->stats().live_streams.load(), 0);
  // New RPCs are refused once shut down, also a request that a serving
  // server would answer OK.
  grpc::ClientContext late;
  late.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(2));
  v1::ReconstructFrameRequest request;
  *request.mutable_config() = MakeConfig(16, 16);
  *request.mutable_frame() = MakeFrame(0, 16, 16);
  v1::DepthResult ignored;
  const grpc::Status late_status =
      stub_->ReconstructFrame(&late, request, &ignored);
  EXPECT_EQ(late_status.error_code(), grpc::StatusCode::UNAVAILABLE)
      << late_status.error_message();
}

// A client that has half-closed, with every frame read, has nothing to
// re-send: its stream ends OK once the results are written.
TEST_F(ServerShutdownTest, AStreamWhoseClientHalfClosedEndsOk) {
  constexpr int kFrames = 3;  // fewer than max_in_flight: all read
  SlowReader reader(server_->port(), kFrames);
  ASSERT_EQ(WaitUntilReadsStall(*server_), kFrames);
  std::thread stopper([&] { server_->Shutdown(std::chrono::seconds(20)); });
  std::vector<std::uint64_t> ids;
  const grpc::Status status = reader.ReadAll(&ids);
  stopper.join();
  EXPECT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(ids, Iota(kFrames));
}

// A stream with nothing in flight ends at once, its read still waiting for
// the client: the shutdown does not wait for the grace period.
TEST_F(ServerShutdownTest, AnIdleStreamEndsAtOnce) {
  grpc::ClientContext context;
  std::unique_ptr<Stream> stream = OpenServedStream(&context);
  const auto start = std::chrono::steady_clock::now();
  server_->Shutdown(std::chrono::seconds(20));
  const double waited = SecondsSince(start);
  RecordProperty("shutdown_ms", static_cast<int>(waited * 1000));
  EXPECT_LT(waited, 5.0);
  v1::DepthResult r;
  EXPECT_FALSE(stream->Read(&r));
  const grpc::Status status = stream->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(status.error_message().rfind(kDrainingPrefix, 0), 0u)
      << status.error_message();
}

// Frames whose results the client never reads cannot be answered: after
// the grace period the stream is cancelled and shutdown completes.
TEST_F(ServerShutdownTest, StreamsThatOutliveTheGracePeriodAreCancelled) {
  SlowReader reader(server_->port(), 40);
  ASSERT_GT(WaitUntilReadsStall(*server_), 0);
  const auto start = std::chrono::steady_clock::now();
  server_->Shutdown(std::chrono::milliseconds(300));
  EXPECT_LT(SecondsSince(start), 5.0);
  std::vector<std::uint64_t> ids;
  EXPECT_FALSE(reader.ReadAll(&ids).ok());
}

TEST_F(ServerShutdownTest, AnIdleServerDoesNotWaitForTheGracePeriod) {
  // Clients that only health-checked or made unary calls keep their
  // connections open; shutdown must not wait for them.
  auto health = grpc::health::v1::Health::NewStub(channel_);
  grpc::ClientContext context;
  grpc::health::v1::HealthCheckResponse response;
  ASSERT_TRUE(health->Check(&context, {}, &response).ok());
  v1::ReconstructFrameRequest request;
  *request.mutable_config() = MakeConfig(kRows, kCols);
  *request.mutable_frame() = MakeFrame(1, kRows, kCols);
  grpc::ClientContext unary;
  v1::DepthResult r;
  ASSERT_TRUE(stub_->ReconstructFrame(&unary, request, &r).ok());
  const auto start = std::chrono::steady_clock::now();
  server_->Shutdown(std::chrono::seconds(20));
  const double waited = SecondsSince(start);
  RecordProperty("idle_shutdown_ms", static_cast<int>(waited * 1000));
  EXPECT_LT(waited, 10.0);
}

// --max-connection-age-s: the connection gets GOAWAY after about the age
// and is closed --grace-period-s later, ending the stream on it with
// UNAVAILABLE (the client's cue to reconnect and re-send); the channel
// then connects again and a new stream is served.
TEST_F(ServerShutdownTest, MaxConnectionAgeEndsLongLivedConnections) {
  server::ServerOptions o = TestOptions(dir_);
  o.max_connection_age_s = 1.0;
  o.grace_period_s = 0.5;
  Restart(o);
  grpc::ClientContext context;
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<Stream> stream = OpenServedStream(&context);
  v1::DepthResult r;
  EXPECT_FALSE(stream->Read(&r));  // blocks until the connection goes
  const double lived = SecondsSince(start);
  const grpc::Status status = stream->Finish();
  RecordProperty("stream_lived_ms", static_cast<int>(lived * 1000));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE)
      << status.error_message();
  EXPECT_GT(lived, 0.8);   // 1 s - 10 % jitter
  EXPECT_LT(lived, 10.0);  // 1 s + 10 % + 0.5 s grace, with margin
  grpc::ClientContext again;
  std::unique_ptr<Stream> next = OpenServedStream(&again);
  next->WritesDone();
  while (next->Read(&r)) {
  }
  EXPECT_TRUE(next->Finish().ok());
}

}  // namespace
}  // namespace tof::testing
