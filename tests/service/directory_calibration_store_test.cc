// Tests of the directory calibration store: round trips, versioning,
// validation, durability layout, crash safety, and several stores (as
// several processes would) sharing one directory.

#include "tof/server/directory_calibration_store.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <thread>

#include "service/test_dir.h"
#include "tof/wire/array_codec.h"
#include "tof/wire/calibration_codec.h"

namespace tof::server {
namespace {

namespace fs = std::filesystem;
using tof::testing::TempDir;

v1::Calibration MakeCalibration(const std::string& id, double gain_phase) {
  CalibrationData data;
  data.id = id;
  data.irf_gains = PhasorVector::Constant(16, std::polar(1.0, gain_phase));
  v1::Calibration proto;
  wire::CalibrationToProto(data, &proto);
  proto.set_sensor_id("sensor-" + id);
  (*proto.mutable_metadata())["operator"] = "lab";
  return proto;
}

// No periodic re-scan unless asked: the tests say when the directory is read.
std::unique_ptr<DirectoryCalibrationStore> OpenStore(
    const std::string& dir,
    std::chrono::milliseconds rescan_interval = std::chrono::milliseconds(0)) {
  DirectoryCalibrationStore::Options options;
  options.rescan_interval = rescan_interval;
  std::unique_ptr<DirectoryCalibrationStore> store;
  grpc::Status s = DirectoryCalibrationStore::Open(dir, options, &store);
  EXPECT_TRUE(s.ok()) << s.error_message();
  return store;
}

TEST(DirectoryCalibrationStore, PutAssignsVersionsAndGetReturnsThem) {
  TempDir dir;
  auto store = OpenStore(dir.path());
  CalibrationStore::Entry e1, e2;
  ASSERT_TRUE(store->Put(MakeCalibration("cam", 0.1), &e1).ok());
  ASSERT_TRUE(store->Put(MakeCalibration("cam", 0.2), &e2).ok());
  EXPECT_EQ(e1.proto->version(), 1u);
  EXPECT_EQ(e2.proto->version(), 2u);
  EXPECT_GT(e1.proto->create_time_ns(), 0);
  EXPECT_EQ(e2.data->version, 2);
  EXPECT_TRUE(fs::exists(dir.Sub("cam/v1.pb")));
  EXPECT_TRUE(fs::exists(dir.Sub("cam/v2.pb")));

  CalibrationStore::Entry got;
  ASSERT_TRUE(store->Get("cam", 0, &got).ok());
  EXPECT_EQ(got.proto->version(), 2u);
  EXPECT_NEAR(std::arg(got.data->irf_gains(0)), 0.2, 1e-12);
  ASSERT_TRUE(store->Get("cam", 1, &got).ok());
  EXPECT_NEAR(std::arg(got.data->irf_gains(0)), 0.1, 1e-12);
  EXPECT_EQ(got.proto->sensor_id(), "sensor-cam");
  EXPECT_EQ(got.proto->metadata().at("operator"), "lab");

  EXPECT_EQ(store->Get("cam", 7, &got).error_code(),
            grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(store->Get("nope", 0, &got).error_code(),
            grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(store->Get("../x", 0, &got).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(store->version_count(), 2u);
}

TEST(DirectoryCalibrationStore, RejectsBadIdsAndInvalidCalibrations) {
  TempDir dir;
  auto store = OpenStore(dir.path());
  for (const char* id : {"", "..", "a/b", "../../etc/passwd", "with space"}) {
    grpc::Status s = store->Put(MakeCalibration(id, 0), nullptr);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << id;
    EXPECT_NE(s.error_message().find("calibration.id"), std::string::npos);
  }
  v1::Calibration bad = MakeCalibration("ok", 0);
  wire::PackPhasorVector(PhasorVector::Ones(3), bad.mutable_irf_gains());
  grpc::Status s = store->Put(bad, nullptr);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("calibration.irf_gains"), std::string::npos)
      << s.error_message();
  EXPECT_EQ(store->version_count(), 0u);
  // Nothing but the root directory was created.
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(DirectoryCalibrationStore, ListAndDelete) {
  TempDir dir;
  auto store = OpenStore(dir.path());
  for (const char* id : {"b", "a", "b"}) {
    ASSERT_TRUE(store->Put(MakeCalibration(id, 0.3), nullptr).ok());
  }
  std::vector<v1::CalibrationSummary> list;
  ASSERT_TRUE(store->List("", &list).ok());
  ASSERT_EQ(list.size(), 3u);
  EXPECT_EQ(list[0].id(), "a");
  EXPECT_EQ(list[1].id(), "b");
  EXPECT_EQ(list[1].version(), 1u);
  EXPECT_EQ(list[2].version(), 2u);
  EXPECT_TRUE(list[0].has_irf_gains());
  EXPECT_FALSE(list[0].has_compensation());
  ASSERT_TRUE(store->List("b", &list).ok());
  EXPECT_EQ(list.size(), 2u);

  std::uint32_t deleted = 0;
  ASSERT_TRUE(store->Delete("b", 1, &deleted).ok());
  EXPECT_EQ(deleted, 1u);
  EXPECT_FALSE(fs::exists(dir.Sub("b/v1.pb")));
  EXPECT_EQ(store->Delete("b", 1, &deleted).error_code(),
            grpc::StatusCode::NOT_FOUND);
  ASSERT_TRUE(store->Delete("a", 0, &deleted).ok());
  EXPECT_EQ(deleted, 1u);
  EXPECT_FALSE(fs::exists(dir.Sub("a/v1.pb")));
  EXPECT_TRUE(fs::exists(dir.Sub("a/v1.deleted")));  // the tombstone
  // A new version never reuses a deleted number within the process.
  CalibrationStore::Entry e;
  ASSERT_TRUE(store->Put(MakeCalibration("b", 0), &e).ok());
  EXPECT_EQ(e.proto->version(), 3u);
  EXPECT_EQ(store->version_count(), 2u);
}

// A client pinned to (id, version) must never get other data under it.
TEST(DirectoryCalibrationStore,
     DeletedVersionNumbersAreNotReusedAfterARestart) {
  TempDir dir;
  {
    auto store = OpenStore(dir.path());
    ASSERT_TRUE(store->Put(MakeCalibration("live", 0.1), nullptr).ok());
    ASSERT_TRUE(store->Put(MakeCalibration("live", 0.2), nullptr).ok());
    ASSERT_TRUE(store->Put(MakeCalibration("kept", 0.3), nullptr).ok());
    ASSERT_TRUE(store->Put(MakeCalibration("kept", 0.4), nullptr).ok());
    std::uint32_t deleted = 0;
    ASSERT_TRUE(store->Delete("live", 0, &deleted).ok());
    EXPECT_EQ(deleted, 2u);
    ASSERT_TRUE(store->Delete("kept", 2, &deleted).ok());
  }
  auto store = OpenStore(dir.path());
  EXPECT_EQ(store->load_report().loaded, 1);
  EXPECT_TRUE(store->load_report().problems.empty());
  std::vector<v1::CalibrationSummary> list;
  ASSERT_TRUE(store->List("", &list).ok());
  ASSERT_EQ(list.size(), 1u);  // kept v1; "live" has no version left
  CalibrationStore::Entry e;
  ASSERT_TRUE(store->Put(MakeCalibration("live", 0.5), &e).ok());
  EXPECT_EQ(e.proto->version(), 3u);
  ASSERT_TRUE(store->Put(MakeCalibration("kept", 0.6), &e).ok());
  EXPECT_EQ(e.proto->version(), 3u);
}

TEST(DirectoryCalibrationStore,
     ADeleteInterruptedAfterItsTombstoneCompletesOnLoad) {
  TempDir dir;
  {
    auto store = OpenStore(dir.path());
    ASSERT_TRUE(store->Put(MakeCalibration("x", 0.1), nullptr).ok());
    ASSERT_TRUE(store->Put(MakeCalibration("x", 0.2), nullptr).ok());
  }
  // What a process killed between Delete's durable tombstone and its unlink
  // leaves: both files of version 1.
  const fs::path id_dir = fs::path(dir.path()) / "x";
  ASSERT_TRUE(fs::exists(id_dir / "v1.pb"));
  std::ofstream(id_dir / "v1.deleted").close();
  auto store = OpenStore(dir.path());
  EXPECT_EQ(store->load_report().loaded, 1);
  std::vector<v1::CalibrationSummary> list;
  ASSERT_TRUE(store->List("x", &list).ok());
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0].version(), 2u);
  CalibrationStore::Entry e;
  EXPECT_EQ(store->Get("x", 1, &e).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_FALSE(fs::exists(id_dir / "v1.pb")) << "the delete was not finished";
}

TEST(DirectoryCalibrationStore, ReloadsEverythingAfterRestart) {
  TempDir dir;
  {
    auto store = OpenStore(dir.path());
    ASSERT_TRUE(store->Put(MakeCalibration("x", 0.5), nullptr).ok());
    ASSERT_TRUE(store->Put(MakeCalibration("x", 0.6), nullptr).ok());
    ASSERT_TRUE(store->Put(MakeCalibration("y", 0.7), nullptr).ok());
  }
  auto store = OpenStore(dir.path());
  EXPECT_EQ(store->load_report().loaded, 3);
  EXPECT_TRUE(store->load_report().problems.empty());
  CalibrationStore::Entry e;
  ASSERT_TRUE(store->Get("x", 0, &e).ok());
  EXPECT_EQ(e.proto->version(), 2u);
  EXPECT_NEAR(std::arg(e.data->irf_gains(5)), 0.6, 1e-12);
  ASSERT_TRUE(store->Put(MakeCalibration("x", 0.8), &e).ok());
  EXPECT_EQ(e.proto->version(), 3u);
}

TEST(DirectoryCalibrationStore, CrashBeforeLinkKeepsTheLastGoodVersion) {
  TempDir dir;
  std::string temp_path;
  {
    auto store = OpenStore(dir.path());
    ASSERT_TRUE(store->Put(MakeCalibration("cam", 0.1), nullptr).ok());
    // Simulate the process dying after the temporary file is written but
    // before it is linked: truncate it to half and abort the write.
    store->SetBeforeLinkHookForTest([&](const std::string& path) {
      temp_path = path;
      fs::resize_file(path, fs::file_size(path) / 2);
      throw std::runtime_error("simulated crash");
    });
    EXPECT_THROW((void)store->Put(MakeCalibration("cam", 0.9), nullptr),
                 std::runtime_error);
  }
  ASSERT_FALSE(temp_path.empty());
  ASSERT_TRUE(fs::exists(temp_path));  // the crash left it behind
  EXPECT_FALSE(fs::exists(dir.Sub("cam/v2.pb")));

  auto store = OpenStore(dir.path());
  EXPECT_EQ(store->load_report().loaded, 1);
  EXPECT_EQ(store->load_report().removed_temp_files, 1);
  EXPECT_FALSE(fs::exists(temp_path));
  CalibrationStore::Entry e;
  ASSERT_TRUE(store->Get("cam", 0, &e).ok());
  EXPECT_EQ(e.proto->version(), 1u);
  EXPECT_NEAR(std::arg(e.data->irf_gains(0)), 0.1, 1e-12);
}

TEST(DirectoryCalibrationStore, ProcessKilledWhileWritingLeavesALoadableStore) {
  // A child process writes versions as fast as it can and is SIGKILLed at
  // an arbitrary moment; every version on disk must still load, and the
  // newest one must be intact.
  for (int round = 0; round < 3; ++round) {
    TempDir dir;
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      std::unique_ptr<DirectoryCalibrationStore> store;
      if (!DirectoryCalibrationStore::Open(dir.path(), &store).ok()) ::_exit(1);
      for (int i = 0;; ++i) {
        (void)store->Put(MakeCalibration(i % 2 ? "a" : "b", 0.001 * i),
                         nullptr);
      }
    }
    // Kill it at a different moment each round, once it has written at
    // least one version of each id.
    const auto give_up =
        std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (
        !(fs::exists(dir.Sub("a/v1.pb")) && fs::exists(dir.Sub("b/v1.pb"))) &&
        std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20 + 60 * round));
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status));

    auto store = OpenStore(dir.path());
    EXPECT_TRUE(store->load_report().problems.empty())
        << store->load_report().problems.front();
    EXPECT_GT(store->load_report().loaded, 0);
    EXPECT_LE(store->load_report().removed_temp_files, 1);
    // Temp files are gone, except an empty one the kill left between its
    // creation and its lock: the store cannot tell it from a write that is
    // starting, so it leaves it to a later scan (kUnlockedEmptyTempGrace).
    std::size_t files = 0;
    std::string names;
    for (const auto& id_dir : fs::directory_iterator(dir.path())) {
      for (const auto& f : fs::directory_iterator(id_dir.path())) {
        const std::string name = f.path().filename().string();
        if (name.front() == '.' && fs::file_size(f.path()) == 0) continue;
        names += " " + name;
        ++files;
      }
    }
    EXPECT_EQ(files, store->version_count()) << names;
    CalibrationStore::Entry e;
    ASSERT_TRUE(store->Get("b", 0, &e).ok());
    EXPECT_EQ(e.data->irf_gains.size(), 16);
  }
}

TEST(DirectoryCalibrationStore, CorruptFilesAreReportedAndSkipped) {
  TempDir dir;
  {
    auto store = OpenStore(dir.path());
    ASSERT_TRUE(store->Put(MakeCalibration("good", 0.1), nullptr).ok());
    ASSERT_TRUE(store->Put(MakeCalibration("good", 0.2), nullptr).ok());
  }
  // v2 truncated in the middle (not a parseable message any more).
  const std::string v2 = dir.Sub("good/v2.pb");
  fs::resize_file(v2, fs::file_size(v2) - 7);
  // Garbage bytes under a valid name.
  fs::create_directory(dir.Sub("junk"));
  std::ofstream(dir.Sub("junk/v1.pb"), std::ios::binary)
      << "\xff\xff\xff\xff garbage";
  // A valid file whose content claims another id.
  fs::create_directory(dir.Sub("moved"));
  fs::copy_file(dir.Sub("good/v1.pb"), dir.Sub("moved/v1.pb"));
  // Names the store does not own.
  std::ofstream(dir.Sub("README")) << "hello";
  fs::create_directory(dir.Sub("bad id"));
  std::ofstream(dir.Sub("good/notes.txt")) << "x";

  auto store = OpenStore(dir.path());
  EXPECT_EQ(store->load_report().loaded, 1);
  EXPECT_EQ(store->load_report().problems.size(), 6u);
  CalibrationStore::Entry e;
  ASSERT_TRUE(store->Get("good", 0, &e).ok());
  EXPECT_EQ(e.proto->version(), 1u);
  EXPECT_EQ(store->Get("junk", 0, &e).error_code(),
            grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(store->Get("moved", 0, &e).error_code(),
            grpc::StatusCode::NOT_FOUND);
  // The next write skips past the corrupt version rather than overwrite a
  // file still on disk.
  ASSERT_TRUE(store->Put(MakeCalibration("good", 0.3), &e).ok());
  EXPECT_EQ(e.proto->version(), 3u);
  EXPECT_TRUE(fs::exists(v2));
}

TEST(DirectoryCalibrationStore, SnapshotsSurviveNewVersionsAndDeletes) {
  TempDir dir;
  auto store = OpenStore(dir.path());
  CalibrationStore::Entry held;
  ASSERT_TRUE(store->Put(MakeCalibration("cam", 0.1), &held).ok());
  ASSERT_TRUE(store->Put(MakeCalibration("cam", 0.2), nullptr).ok());
  std::uint32_t deleted = 0;
  ASSERT_TRUE(store->Delete("cam", 0, &deleted).ok());
  EXPECT_EQ(deleted, 2u);
  EXPECT_NEAR(std::arg(held.data->irf_gains(0)), 0.1, 1e-12);
  EXPECT_EQ(held.proto->version(), 1u);
}

// Records the durability calls in order (file names only) and fails the
// first call whose record starts with `fail_prefix`.
class RecordingFileSystem final : public FileSystem {
 public:
  std::vector<std::string> calls;
  std::string fail_prefix;

  int Open(const std::string& path, int flags, mode_t mode) override {
    if (flags & O_EXCL) {
      if (Fail("create " + Name(path))) return -1;
    }
    return FileSystem::Open(path, flags, mode);
  }
  ssize_t Write(int fd,
                const std::string& path,
                const char* data,
                std::size_t size) override {
    if (Fail("write " + Name(path))) return -1;
    return FileSystem::Write(fd, path, data, size);
  }
  int Fsync(int fd, const std::string& path) override {
    if (Fail("fsync " + Name(path))) return -1;
    return FileSystem::Fsync(fd, path);
  }
  int Link(const std::string& from, const std::string& to) override {
    if (Fail("link " + Name(from) + " " + Name(to))) return -1;
    return FileSystem::Link(from, to);
  }
  int Unlink(const std::string& path) override {
    if (Fail("unlink " + Name(path))) return -1;
    return FileSystem::Unlink(path);
  }

 private:
  // Temporary names vary: ".v1.pb.tmp-host-pid-n" -> "tmp".
  static std::string Name(const std::string& path) {
    const std::string name = fs::path(path).filename().string();
    return name.find(".tmp-") != std::string::npos ? "tmp" : name;
  }
  bool Fail(const std::string& call) {
    calls.push_back(call);
    if (!fail_prefix.empty() && call.rfind(fail_prefix, 0) == 0) {
      fail_prefix.clear();
      errno = EIO;
      return true;
    }
    return false;
  }
};

std::unique_ptr<DirectoryCalibrationStore> OpenStoreOn(
    const std::string& dir, FileSystem* file_system) {
  DirectoryCalibrationStore::Options options;
  options.rescan_interval = std::chrono::milliseconds(0);
  options.file_system = file_system;
  std::unique_ptr<DirectoryCalibrationStore> store;
  EXPECT_TRUE(DirectoryCalibrationStore::Open(dir, options, &store).ok());
  return store;
}

// A version is durable before it is visible: its bytes are written and
// fsync'ed before the link gives it its name, and the directory is fsync'ed
// after; a delete makes its tombstone durable before the file goes.
TEST(DirectoryCalibrationStore, WritesAreDurableInOrder) {
  TempDir dir;
  RecordingFileSystem rec;
  auto store = OpenStoreOn(dir.path(), &rec);
  ASSERT_TRUE(store->Put(MakeCalibration("cam", 0.1), nullptr).ok());
  const std::string id_dir = fs::path(dir.Sub("cam")).filename().string();
  EXPECT_EQ(rec.calls,
            (std::vector<std::string>{
                "fsync " + fs::path(dir.path()).filename().string(),
                "create tmp",
                "write tmp",
                "fsync tmp",
                "link tmp v1.pb",
                "unlink tmp",
                "fsync cam"}));
  rec.calls.clear();
  std::uint32_t deleted = 0;
  ASSERT_TRUE(store->Delete("cam", 1, &deleted).ok());
  EXPECT_EQ(
      rec.calls,
      (std::vector<std::string>{
          "create v1.deleted", "fsync cam", "unlink v1.pb", "fsync cam"}));
}

// A failure at any step before the link leaves no version behind, names the
// call and the file, and the next write still works.
TEST(DirectoryCalibrationStore, AFailedStepBeforeTheLinkStoresNothing) {
  for (const char* step :
       {"create tmp", "write tmp", "fsync tmp", "link tmp"}) {
    TempDir dir;
    RecordingFileSystem rec;
    auto store = OpenStoreOn(dir.path(), &rec);
    rec.fail_prefix = step;
    grpc::Status s = store->Put(MakeCalibration("cam", 0.1), nullptr);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INTERNAL) << step;
    EXPECT_NE(s.error_message().find("Input/output error"), std::string::npos)
        << step << ": " << s.error_message();
    EXPECT_FALSE(fs::exists(dir.Sub("cam/v1.pb"))) << step;
    EXPECT_EQ(store->version_count(), 0u) << step;
    std::size_t leftovers = 0;
    for (const auto& f : fs::directory_iterator(dir.Sub("cam"))) {
      leftovers +=
          f.path().filename().string().find(".tmp-") != std::string::npos;
    }
    EXPECT_EQ(leftovers, 0u) << step;
    CalibrationStore::Entry e;
    ASSERT_TRUE(store->Put(MakeCalibration("cam", 0.2), &e).ok()) << step;
    EXPECT_EQ(e.proto->version(), 1u) << step;
  }
}

// A delete whose tombstone cannot be made durable removes nothing.
TEST(DirectoryCalibrationStore, AFailedTombstoneKeepsTheVersion) {
  TempDir dir;
  RecordingFileSystem rec;
  auto store = OpenStoreOn(dir.path(), &rec);
  ASSERT_TRUE(store->Put(MakeCalibration("cam", 0.1), nullptr).ok());
  rec.fail_prefix = "fsync cam";
  std::uint32_t deleted = 0;
  EXPECT_EQ(store->Delete("cam", 1, &deleted).error_code(),
            grpc::StatusCode::INTERNAL);
  EXPECT_TRUE(fs::exists(dir.Sub("cam/v1.pb")));
  CalibrationStore::Entry e;
  EXPECT_TRUE(store->Get("cam", 1, &e).ok());
}

// An earlier layout recorded an id's highest version in last_version; its
// numbers stay used.
TEST(DirectoryCalibrationStore, LegacyLastVersionFileKeepsItsNumbersUsed) {
  TempDir dir;
  fs::create_directory(dir.Sub("cam"));
  std::ofstream(dir.Sub("cam/last_version")) << "7\n";
  auto store = OpenStore(dir.path());
  CalibrationStore::Entry e;
  ASSERT_TRUE(store->Put(MakeCalibration("cam", 0.1), &e).ok());
  EXPECT_EQ(e.proto->version(), 8u);
}

// Two stores on one directory, as two server processes sharing it: neither
// overwrites the other's versions, each sees the other's writes on a miss
// and by its periodic re-scan, and deletes travel the same way.
TEST(DirectoryCalibrationStore,
     StoresSharingADirectoryNeverOverwriteEachOther) {
  TempDir dir;
  auto a = OpenStore(dir.path());
  auto b = OpenStore(dir.path(), std::chrono::milliseconds(50));
  CalibrationStore::Entry ea, eb;
  ASSERT_TRUE(a->Put(MakeCalibration("cam", 0.1), &ea).ok());
  // b has not re-scanned yet, yet must not hand out 1 again.
  ASSERT_TRUE(b->Put(MakeCalibration("cam", 0.2), &eb).ok());
  EXPECT_EQ(ea.proto->version(), 1u);
  EXPECT_EQ(eb.proto->version(), 2u);

  // a learns of v2 on a miss.
  CalibrationStore::Entry got;
  ASSERT_TRUE(a->Get("cam", 2, &got).ok());
  EXPECT_NEAR(std::arg(got.data->irf_gains(0)), 0.2, 1e-12);
  // b learns of a's v3 as "latest" by its periodic re-scan.
  ASSERT_TRUE(a->Put(MakeCalibration("cam", 0.3), nullptr).ok());
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (std::chrono::steady_clock::now() < until &&
         !(b->Get("cam", 0, &got).ok() && got.proto->version() == 3u)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(got.proto->version(), 3u);

  std::uint32_t deleted = 0;
  ASSERT_TRUE(a->Delete("cam", 3, &deleted).ok());
  EXPECT_EQ(deleted, 1u);
  // b deleting it too finds it gone (its miss re-scan sees the tombstone).
  EXPECT_EQ(b->Delete("cam", 3, &deleted).error_code(),
            grpc::StatusCode::NOT_FOUND);
  ASSERT_TRUE(b->Put(MakeCalibration("cam", 0.4), &eb).ok());
  EXPECT_EQ(eb.proto->version(), 4u);  // 3 stays used
}

// Writers in two processes race for the same numbers: every acknowledged
// version is on disk exactly once with the bytes its writer wrote.
TEST(DirectoryCalibrationStore, TwoProcessesWritingConcurrentlyLoseNothing) {
  TempDir dir;
  constexpr int kPerProcess = 60;
  pid_t children[2];
  for (int p = 0; p < 2; ++p) {
    children[p] = ::fork();
    ASSERT_GE(children[p], 0);
    if (children[p] == 0) {
      auto store = OpenStore(dir.path());
      std::ofstream log(dir.Sub("log-" + std::to_string(p)));
      for (int i = 0; i < kPerProcess; ++i) {
        const double phase = 0.001 * (p * kPerProcess + i);
        CalibrationStore::Entry e;
        if (!store->Put(MakeCalibration("cam", phase), &e).ok()) ::_exit(2);
        log << e.proto->version() << " " << (p * kPerProcess + i) << "\n";
      }
      log.close();
      ::_exit(0);
    }
  }
  for (pid_t child : children) {
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  }
  std::map<std::uint32_t, int> acknowledged;  // version -> writer's index
  for (int p = 0; p < 2; ++p) {
    std::ifstream log(dir.Sub("log-" + std::to_string(p)));
    std::uint32_t v;
    int index;
    while (log >> v >> index) {
      EXPECT_TRUE(acknowledged.emplace(v, index).second)
          << "version " << v << " twice";
    }
  }
  ASSERT_EQ(acknowledged.size(), 2u * kPerProcess);
  EXPECT_EQ(acknowledged.begin()->first, 1u);
  EXPECT_EQ(acknowledged.rbegin()->first, 2u * kPerProcess);
  auto store = OpenStore(dir.path());
  for (const auto& [version, index] : acknowledged) {
    CalibrationStore::Entry e;
    ASSERT_TRUE(store->Get("cam", version, &e).ok()) << version;
    EXPECT_NEAR(std::arg(e.data->irf_gains(0)), 0.001 * index, 1e-12)
        << version;
  }
}

}  // namespace
}  // namespace tof::server
