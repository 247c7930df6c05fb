// DetectMemoryLimit on fake /proc and /sys/fs/cgroup trees: cgroup v2 and
// v1 limits along the process's cgroup path, "no limit" values, MemTotal
// as the fallback and as a cap, and the error when nothing can be read.

#include "tof/server/memory_limit.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "service/test_dir.h"

namespace tof::server {
namespace {

using tof::testing::TempDir;

constexpr std::uint64_t kGiB = std::uint64_t{1} << 30;

void Write(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(
      std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}

// A tree with 16 GiB of RAM; `cgroup` is /proc/self/cgroup.
void MakeTree(const TempDir& dir, const std::string& cgroup) {
  Write(dir.Sub("proc/meminfo"),
        "MemTotal:       16777216 kB\nMemFree:         1000 kB\n");
  Write(dir.Sub("proc/self/cgroup"), cgroup);
}

TEST(MemoryLimit, MemTotalWithoutCgroupLimits) {
  TempDir dir;
  MakeTree(dir, "0::/\n");
  Write(dir.Sub("sys/fs/cgroup/memory.max"), "max\n");
  const StatusOr<MemoryLimit> limit = DetectMemoryLimit(dir.path());
  ASSERT_TRUE(limit.ok()) << limit.status().ToString();
  EXPECT_EQ(limit->bytes, 16 * kGiB);
  EXPECT_NE(limit->source.find("MemTotal"), std::string::npos) << limit->source;
}

TEST(MemoryLimit, CgroupV2TakesTheTightestAlongThePath) {
  TempDir dir;
  MakeTree(dir, "0::/kubepods/pod1/ctr\n");
  Write(dir.Sub("sys/fs/cgroup/memory.max"), "max\n");
  Write(dir.Sub("sys/fs/cgroup/kubepods/memory.max"), "8589934592\n");
  Write(dir.Sub("sys/fs/cgroup/kubepods/pod1/memory.max"), "2147483648\n");
  Write(dir.Sub("sys/fs/cgroup/kubepods/pod1/ctr/memory.max"), "max\n");
  const StatusOr<MemoryLimit> limit = DetectMemoryLimit(dir.path());
  ASSERT_TRUE(limit.ok()) << limit.status().ToString();
  EXPECT_EQ(limit->bytes, 2 * kGiB);
  EXPECT_NE(limit->source.find("kubepods/pod1/memory.max (cgroup v2)"),
            std::string::npos)
      << limit->source;
}

TEST(MemoryLimit, CgroupV2InItsOwnNamespaceReadsTheMount) {
  TempDir dir;
  MakeTree(dir, "0::/\n");
  Write(dir.Sub("sys/fs/cgroup/memory.max"), "536870912\n");
  const StatusOr<MemoryLimit> limit = DetectMemoryLimit(dir.path());
  ASSERT_TRUE(limit.ok()) << limit.status().ToString();
  EXPECT_EQ(limit->bytes, kGiB / 2);
}

TEST(MemoryLimit, CgroupV1MemoryController) {
  TempDir dir;
  MakeTree(dir, "5:cpu,cpuacct:/x\n4:memory:/docker/abc\n0::/\n");
  Write(dir.Sub("sys/fs/cgroup/memory/memory.limit_in_bytes"),
        "9223372036854771712\n");  // the root: no limit
  Write(dir.Sub("sys/fs/cgroup/memory/docker/abc/memory.limit_in_bytes"),
        "1073741824\n");
  const StatusOr<MemoryLimit> limit = DetectMemoryLimit(dir.path());
  ASSERT_TRUE(limit.ok()) << limit.status().ToString();
  EXPECT_EQ(limit->bytes, kGiB);
  EXPECT_NE(limit->source.find("(cgroup v1)"), std::string::npos)
      << limit->source;
}

TEST(MemoryLimit, ALimitAboveTheMachinesRamIsCappedByIt) {
  TempDir dir;
  MakeTree(dir, "0::/\n");
  Write(dir.Sub("sys/fs/cgroup/memory.max"), "68719476736\n");  // 64 GiB
  const StatusOr<MemoryLimit> limit = DetectMemoryLimit(dir.path());
  ASSERT_TRUE(limit.ok()) << limit.status().ToString();
  EXPECT_EQ(limit->bytes, 16 * kGiB);
}

TEST(MemoryLimit, NothingReadableIsAnErrorNamingTheFlags) {
  TempDir dir;
  const StatusOr<MemoryLimit> limit = DetectMemoryLimit(dir.path());
  ASSERT_FALSE(limit.ok());
  EXPECT_NE(limit.status().message().find("--max-in-flight-bytes"),
            std::string::npos)
      << limit.status().message();
}

TEST(MemoryLimit, ThisMachineHasOne) {
  const StatusOr<MemoryLimit> limit = DetectMemoryLimit();
  ASSERT_TRUE(limit.ok()) << limit.status().ToString();
  EXPECT_GT(limit->bytes, 64u << 20);
  RecordProperty("memory_limit_mib", static_cast<int>(limit->bytes >> 20));
  RecordProperty("source", limit->source);
}

}  // namespace
}  // namespace tof::server
