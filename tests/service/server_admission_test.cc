// Server-wide admission, in-process: --max-streams (one more stream gets
// RESOURCE_EXHAUSTED naming the flag; every way a stream ends frees its
// slot) and --max-in-flight-bytes (streams stop reading when the budget
// is full and resume when it frees, no frame fails; a frame larger than
// the budget passes; a stream is served while others hold the budget).

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <prometheus/metric_family.h>

#include <chrono>
#include <thread>
#include <vector>

#include "service/server_fixture.h"
#include "service/slow_reader.h"

namespace tof::testing {
namespace {

constexpr int kRows = 16;
constexpr int kCols = 24;

using Stream =
    grpc::ClientReaderWriter<v1::ReconstructRequest, v1::DepthResult>;

std::vector<std::uint64_t> Iota(int n) {
  std::vector<std::uint64_t> ids;
  for (int i = 0; i < n; ++i) ids.push_back(static_cast<std::uint64_t>(i));
  return ids;
}

// The raw request bytes of one SlowReader frame (float32 samples plus a few
// bytes of framing) and what a stream reserves for it.
constexpr std::uint64_t kSlowFrameSamples =
    std::uint64_t{SlowReader::kRows} * SlowReader::kCols * 4 * sizeof(float);

class ServerAdmissionTest : public InProcessServerTest {
 protected:
  // Streams `frames` small frames on a new stream and reads every result;
  // returns the stream's status (results are checked for order and OK).
  grpc::Status StreamSmallFrames(int frames) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() +
                         std::chrono::seconds(30));
    std::unique_ptr<Stream> stream = stub_->Reconstruct(&context);
    std::thread writer([&] {
      if (!stream->Write(ConfigRequest(MakeConfig(kRows, kCols)))) return;
      for (int i = 0; i < frames; ++i) {
        if (!stream->Write(FrameRequest(MakeFrame(i, kRows, kCols)))) return;
      }
      stream->WritesDone();
    });
    v1::DepthResult r;
    int n = 0;
    while (stream->Read(&r)) {
      EXPECT_EQ(r.status_code(), 0) << r.error_message();
      EXPECT_EQ(r.frame_id(), static_cast<std::uint64_t>(n));
      ++n;
    }
    writer.join();
    const grpc::Status status = stream->Finish();
    if (status.ok()) {
      EXPECT_EQ(n, frames);
    }
    return status;
  }
};

TEST_F(ServerAdmissionTest, OneStreamMoreThanMaxStreamsIsRefusedNamingTheFlag) {
  server::ServerOptions o = TestOptions(dir_);
  o.max_streams = 2;
  Restart(o);
  EXPECT_EQ(server_->max_streams(), 2u);
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  std::vector<std::unique_ptr<Stream>> open;
  for (int i = 0; i < 2; ++i) {
    contexts.push_back(std::make_unique<grpc::ClientContext>());
    open.push_back(stub_->Reconstruct(contexts.back().get()));
    ASSERT_TRUE(open.back()->Write(ConfigRequest(MakeConfig(kRows, kCols))));
    ASSERT_TRUE(open.back()->Write(FrameRequest(MakeFrame(0, kRows, kCols))));
    v1::DepthResult r;
    ASSERT_TRUE(open.back()->Read(&r));
  }
  grpc::ClientContext context;
  std::unique_ptr<Stream> refused = stub_->Reconstruct(&context);
  refused->Write(ConfigRequest(MakeConfig(kRows, kCols)));
  v1::DepthResult r;
  EXPECT_FALSE(refused->Read(&r));
  const grpc::Status status = refused->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(status.error_message().find("--max-streams 2"), std::string::npos)
      << status.error_message();
  EXPECT_EQ(server_->metrics().rejected_streams().Value(), 1);
  EXPECT_EQ(RpcErrors(server_->metrics(), "Reconstruct", "RESOURCE_EXHAUSTED"),
            1);
  for (auto& stream : open) {
    stream->WritesDone();
    while (stream->Read(&r)) {
    }
    EXPECT_TRUE(stream->Finish().ok());
  }
}

// With --max-streams 1, each way a stream can end must free the one slot,
// or the stream after it would be refused (a stream cancelled while parked
// for the budget: CancellingAParkedStreamGivesBackItsBytes).
TEST_F(ServerAdmissionTest, EveryWayAStreamEndsFreesItsSlot) {
  server::ServerOptions o = TestOptions(dir_);
  o.max_streams = 1;
  o.max_cadzow_pixel_iterations = 1;  // so a Cadzow config is refused
  Restart(o);
  const auto end_by = [&](const std::string& how) {
    grpc::ClientContext context;
    if (how == "deadline") {
      context.set_deadline(std::chrono::system_clock::now() +
                           std::chrono::milliseconds(300));
    }
    std::unique_ptr<Stream> stream = stub_->Reconstruct(&context);
    v1::StreamConfig config = MakeConfig(kRows, kCols);
    if (how == "bad config") config.add_refinements(v1::REFINEMENT_CADZOW);
    ASSERT_TRUE(stream->Write(ConfigRequest(config)));
    v1::DepthResult r;
    if (how != "bad config") {
      ASSERT_TRUE(stream->Write(FrameRequest(MakeFrame(0, kRows, kCols))));
      ASSERT_TRUE(stream->Read(&r));
    }
    if (how == "half-close") stream->WritesDone();
    if (how == "config again") stream->Write(ConfigRequest(config));
    if (how == "cancel") context.TryCancel();
    while (stream->Read(&r)) {
    }
    const grpc::Status status = stream->Finish();
    EXPECT_EQ(status.ok(), how == "half-close")
        << how << ": " << status.error_message();
    ASSERT_TRUE(WaitFor([&] { return server_->stats().live_streams == 0; }))
        << how;
    EXPECT_TRUE(StreamSmallFrames(2).ok()) << "after " << how;
    ASSERT_TRUE(WaitFor([&] { return server_->stats().live_streams == 0; }));
  };
  for (const char* how :
       {"half-close", "cancel", "deadline", "bad config", "config again"}) {
    end_by(how);
  }
  EXPECT_EQ(server_->metrics().rejected_streams().Value(), 0);
  EXPECT_EQ(server_->metrics().active_streams().Value(), 0);
  EXPECT_EQ(server_->budget().taken_bytes(), 0u);
}

// Two clients that stop reading: once their frames fill the budget the
// server stops reading them (parked, the per-stream limit not reached);
// when they read again every frame is answered, in order, none failed.
TEST_F(ServerAdmissionTest, AFullBudgetStopsReadingAndReadsResumeWhenItFrees) {
  server::ServerOptions o = TestOptions(dir_);
  o.max_in_flight = 16;  // the budget, not this, is what stops them
  o.max_in_flight_bytes = 3 * kSlowFrameSamples;
  Restart(o);
  constexpr int kFrames = 12;
  SlowReader a(server_->port(), kFrames);
  SlowReader b(server_->port(), kFrames);
  const std::int64_t read_while_stalled = WaitUntilReadsStall(*server_);
  ASSERT_GT(read_while_stalled, 0);
  const double bytes_while_stalled =
      server_->metrics().in_flight_bytes().Value();
  const std::size_t parked = server_->budget().parked_count();
  RecordProperty("frames_read_while_stalled",
                 static_cast<int>(read_while_stalled));
  RecordProperty("in_flight_bytes_while_stalled",
                 static_cast<int>(bytes_while_stalled));
  EXPECT_GE(parked, 1u);  // waiting for the budget, not for max_in_flight
  EXPECT_LT(read_while_stalled, 2 * kFrames);
  EXPECT_GT(bytes_while_stalled, 0);
  // Within the budget, plus at most one frame per stream let past it.
  EXPECT_LE(bytes_while_stalled,
            static_cast<double>(o.max_in_flight_bytes +
                                2 * (kSlowFrameSamples + 4096)));
  std::vector<std::uint64_t> ids_a;
  std::vector<std::uint64_t> ids_b;
  std::vector<int> codes;
  std::thread read_b([&] { EXPECT_TRUE(b.ReadAll(&ids_b, &codes).ok()); });
  EXPECT_TRUE(a.ReadAll(&ids_a, &codes).ok());
  read_b.join();
  EXPECT_EQ(ids_a, Iota(kFrames));
  EXPECT_EQ(ids_b, Iota(kFrames));
  for (int code : codes) EXPECT_EQ(code, 0);
  EXPECT_TRUE(WaitFor([&] { return server_->stats().live_streams == 0; }));
  EXPECT_EQ(server_->metrics().in_flight_bytes().Value(), 0);
  EXPECT_EQ(server_->budget().taken_bytes(), 0u);
  EXPECT_GE(server_->metrics()
                .admission_wait_seconds()
                .Collect()
                .histogram.sample_count,
            parked);
}

// A client cancelling while its stream waits for the budget frees the
// stream and everything it held.
TEST_F(ServerAdmissionTest, CancellingAParkedStreamGivesBackItsBytes) {
  server::ServerOptions o = TestOptions(dir_);
  o.max_in_flight = 16;
  o.max_in_flight_bytes = 2 * kSlowFrameSamples;
  Restart(o);
  SlowReader a(server_->port(), 12);
  ASSERT_GT(WaitUntilReadsStall(*server_), 0);
  ASSERT_GE(server_->budget().parked_count(), 1u);
  a.Cancel();
  std::vector<std::uint64_t> ids;
  EXPECT_EQ(a.ReadAll(&ids).error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_TRUE(WaitFor([&] { return server_->stats().live_streams == 0; }));
  EXPECT_EQ(server_->budget().taken_bytes(), 0u);
  EXPECT_EQ(server_->budget().parked_count(), 0u);
  EXPECT_EQ(server_->metrics().in_flight_bytes().Value(), 0);
}

// A budget smaller than one frame: each frame passes alone (rule (b) of
// in_flight_budget.h) instead of waiting forever.
TEST_F(ServerAdmissionTest,
       AFrameLargerThanTheBudgetPassesWhenNothingElseIsInFlight) {
  server::ServerOptions o = TestOptions(dir_);
  o.max_in_flight_bytes = 4096;
  Restart(o);
  EXPECT_TRUE(StreamSmallFrames(1).ok());  // 6 KiB frames, 4 KiB budget
  SlowReader reader(server_->port(), 4);   // 1 MiB frames
  std::vector<std::uint64_t> ids;
  EXPECT_TRUE(reader.ReadAll(&ids).ok());
  EXPECT_EQ(ids, Iota(4));
}

// A client that never reads its results holds the whole budget; another
// stream is still served, one frame at a time past the budget.
TEST_F(ServerAdmissionTest, AStreamIsServedWhileAnotherHoldsTheWholeBudget) {
  server::ServerOptions o = TestOptions(dir_);
  o.max_in_flight_bytes = kSlowFrameSamples / 2;
  Restart(o);
  SlowReader stuck(server_->port(), 12);
  ASSERT_GT(WaitUntilReadsStall(*server_), 0);
  ASSERT_GT(server_->budget().taken_bytes(), o.max_in_flight_bytes);
  EXPECT_TRUE(StreamSmallFrames(20).ok());
  std::vector<std::uint64_t> ids;
  EXPECT_TRUE(stuck.ReadAll(&ids).ok());
  EXPECT_EQ(ids, Iota(12));
  EXPECT_TRUE(WaitFor([&] { return server_->stats().live_streams == 0; }));
  EXPECT_EQ(server_->budget().taken_bytes(), 0u);
}

}  // namespace
}  // namespace tof::testing
