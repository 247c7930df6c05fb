// Two tof-server processes sharing one calibration directory (real
// binaries): concurrent writes through both never overwrite or lose a
// version, and each replica serves the other's writes and deletes.

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "service/replica_checks.h"

namespace tof::testing {
namespace {

using std::chrono::milliseconds;

class DirectoryReplicasTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::ofstream(dir_.Sub("token")) << kTestToken;
    for (int i = 0; i < 2; ++i) {
      replicas_.push_back(std::make_unique<ServerProcess>(
          std::vector<std::string>{"--calibration-store",
                                   "dir:" + dir_.Sub("calibrations"),
                                   "--token-file",
                                   dir_.Sub("token")}));
    }
    for (auto& r : replicas_)
      ASSERT_TRUE(r->Serving()) << "replica on " << r->port();
  }

  TempDir dir_;
  std::vector<std::unique_ptr<ServerProcess>> replicas_;
};

TEST_F(DirectoryReplicasTest, ConcurrentWritesGetEachVersionExactlyOnce) {
  const ConcurrentWriteReport r = WriteConcurrently(
      {replicas_[0].get(), replicas_[1].get()}, "cam", 300, 24);
  EXPECT_EQ(r.written, 300);
  EXPECT_EQ(r.duplicates, 0);
  EXPECT_EQ(r.missing, 0);
  EXPECT_EQ(r.mismatched, 0);
  std::size_t files = 0;
  for (const auto& f :
       std::filesystem::directory_iterator(dir_.Sub("calibrations/cam"))) {
    files += f.path().extension() == ".pb";
  }
  EXPECT_EQ(files, 300u);
  std::printf(
      "directory: 2 replicas, 300 concurrent writes: written %d, duplicate "
      "versions %d, missing %d, mismatched reads %d; write latency p50 %.1f ms "
      "p99 %.1f ms\n",
      r.written,
      r.duplicates,
      r.missing,
      r.mismatched,
      1e3 * Percentile(r.latencies_s, 0.5),
      1e3 * Percentile(r.latencies_s, 0.99));
}

TEST_F(DirectoryReplicasTest, EachReplicaServesTheOthersWritesAndDeletes) {
  auto a = ReplicaChannel(*replicas_[0]);
  auto b = ReplicaChannel(*replicas_[1]);
  v1::Calibration out;
  ASSERT_TRUE(WriteCalibration(a, "cam", 0, &out).ok());
  // A pinned version is found on a miss at once.
  EXPECT_LT(
      SecondsUntilStreamsSee(
          b, "cam", out.version(), grpc::StatusCode::OK, milliseconds(3000)),
      0.5);
  // "Latest" on b moves to a's next write by b's periodic re-scan.
  ASSERT_TRUE(WriteCalibration(a, "cam", 3, &out).ok());
  EXPECT_TRUE(WaitFor(
      [&] {
        v1::Calibration got;
        return GetCalibration(b, "cam", 0, &got).ok() &&
               got.version() == out.version();
      },
      milliseconds(2000)));
  ASSERT_TRUE(DeleteCalibration(a, "cam", out.version()).ok());
  EXPECT_LT(SecondsUntilStreamsSee(b,
                                   "cam",
                                   out.version(),
                                   grpc::StatusCode::NOT_FOUND,
                                   milliseconds(3000)),
            1.5);
  // The deleted number stays used on both.
  ASSERT_TRUE(WriteCalibration(b, "cam", 6, &out).ok());
  EXPECT_EQ(out.version(), 3u);
}

}  // namespace
}  // namespace tof::testing
