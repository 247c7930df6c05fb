// The real tof-server under the load: 64 streams of 1024 x 1024
// four-tap float32 frames (16 MiB each) whose results are never read. Its
// resident set (VmRSS) must stay under --max-in-flight-bytes plus a
// constant, a 128 x 128 stream opened meanwhile must get every result, and
// the server must neither crash nor end the slow streams. Label `memory`
// (not `unit`): about half a minute on two cores; it prints the figures.
// RSS against the number of slow streams: scripts/memory-test.sh.

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <thread>

#include "service/process_rss.h"
#include "service/server_fixture.h"
#include "service/server_process.h"
#include "service/slow_stream_load.h"
#include "service/test_dir.h"

namespace tof::testing {
namespace {

constexpr std::int64_t kMiB = 1 << 20;
constexpr std::int64_t kBudget = 256 * kMiB;
constexpr int kSlowStreams = 64;
// What the process holds besides the frames in flight: code and idle heap,
// heap kept for reuse (up to 128 MiB, server/README.md), and per stream
// its connection's HTTP/2 buffers and the results waiting for its slow
// client (measured 4-5 MiB per stream at 64 streams, scripts/memory-test.sh).
// Without the budget 8 such streams alone took 644 MiB.
constexpr std::int64_t kAllowance = 128 * kMiB + kSlowStreams * 8 * kMiB;
constexpr int kSmallSide = 128;
constexpr int kSmallFrames = 20;

TEST(ServerMemory, SlowStreamsStayWithinTheBudgetAndOthersAreServed) {
  TempDir dir;
  ServerProcess server(TOF_SERVER_BINARY,
                       {"--calibration-store",
                        "dir:" + dir.Sub("cal"),
                        "--max-in-flight-bytes",
                        std::to_string(kBudget),
                        "--grace-period-s",
                        "2"});
  ASSERT_TRUE(server.Serving());
  const std::int64_t idle = VmRssBytes(server.pid());
  RssSampler sampler(server.pid());
  std::int64_t settled = 0;
  std::int64_t written = 0;
  {
    SlowStreamLoad load(server.target(), kSlowStreams, 1024, 1024);
    ASSERT_TRUE(load.WaitUntilStalled(std::chrono::seconds(3),
                                      std::chrono::seconds(60)))
        << load.frames_written() << " frames written, still going";
    settled = sampler.now_bytes();
    written = load.frames_written();

    // A small stream opened meanwhile gets every result.
    auto channel = Connect(server.port());
    auto stub = v1::Reconstruction::NewStub(channel);
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() +
                         std::chrono::seconds(30));
    auto stream = stub->Reconstruct(&context);
    std::thread writer([&] {
      if (!stream->Write(ConfigRequest(MakeConfig(kSmallSide, kSmallSide))))
        return;
      for (int i = 0; i < kSmallFrames; ++i) {
        if (!stream->Write(FrameRequest(MakeFrame(i, kSmallSide, kSmallSide))))
          return;
      }
      stream->WritesDone();
    });
    v1::DepthResult r;
    int answered = 0;
    while (stream->Read(&r)) {
      EXPECT_EQ(r.status_code(), 0) << r.error_message();
      EXPECT_EQ(r.frame_id(), static_cast<std::uint64_t>(answered));
      ++answered;
    }
    writer.join();
    const grpc::Status status = stream->Finish();
    EXPECT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(answered, kSmallFrames);
    EXPECT_TRUE(server.Running());
    const std::vector<grpc::StatusCode> ended = load.ended_early();
    std::string codes;
    for (grpc::StatusCode code : ended) codes += " " + std::to_string(code);
    EXPECT_TRUE(ended.empty())
        << ended.size() << " slow streams ended by the server, codes" << codes;
  }
  const std::int64_t peak = sampler.peak_bytes();
  std::printf(
      "tof-server VmRSS with %d slow 1024x1024 float32 streams, "
      "--max-in-flight-bytes %.0f MiB: idle %.0f MiB, peak %.0f MiB, "
      "settled %.0f MiB (%lld frames written)\n",
      kSlowStreams,
      Mebibytes(kBudget),
      Mebibytes(idle),
      Mebibytes(peak),
      Mebibytes(settled),
      static_cast<long long>(written));
  RecordProperty("idle_rss_mib", static_cast<int>(Mebibytes(idle)));
  RecordProperty("peak_rss_mib", static_cast<int>(Mebibytes(peak)));
  RecordProperty("settled_rss_mib", static_cast<int>(Mebibytes(settled)));
  EXPECT_LT(peak, kBudget + kAllowance);
  ASSERT_TRUE(server.Running());
  const int exit_status = server.Kill(SIGTERM);
  EXPECT_TRUE(WIFEXITED(exit_status) && WEXITSTATUS(exit_status) == 0)
      << "wait status " << exit_status;
}

}  // namespace
}  // namespace tof::testing
