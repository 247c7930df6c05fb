#include "tof/server/directory_calibration_store.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "tof/wire/calibration_codec.h"

namespace tof::server {
namespace {

namespace fs = std::filesystem;

// Largest calibration file the loader reads (a 256-harmonic plan with both
// compensation matrices is ~2 MiB).
constexpr std::uintmax_t kMaxCalibrationFileBytes = 256ull * 1024 * 1024;
constexpr std::string_view kTempMarker = ".tmp-";
constexpr std::string_view kVersionSuffix = ".pb";
constexpr std::string_view kTombstoneSuffix = ".deleted";
// Read-only: the highest version of an id, as an earlier layout recorded it.
constexpr char kLegacyLastVersionFile[] = "last_version";
// Numbers Put tries before giving up when other processes keep taking them.
constexpr int kMaxPutAttempts = 64;

std::string ErrnoText(const std::string& what, const std::string& path) {
  return what + " " + path + ": " + std::strerror(errno);
}

grpc::Status Internal(std::string message) {
  return grpc::Status(grpc::StatusCode::INTERNAL, std::move(message));
}

// Closes its descriptor on every path out, exceptions included (which also
// releases a flock held on it).
class FileDescriptor final {
 public:
  explicit FileDescriptor(int fd) : fd_(fd) {}
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

std::string NumberedName(std::uint32_t version, std::string_view suffix) {
  std::string name(1, 'v');
  name += std::to_string(version);
  name += suffix;
  return name;
}

std::string VersionFileName(std::uint32_t version) {
  return NumberedName(version, kVersionSuffix);
}

std::string TombstoneName(std::uint32_t version) {
  return NumberedName(version, kTombstoneSuffix);
}

// "v12<suffix>" -> 12; 0 when the name has another form.
std::uint32_t ParseNumberedName(const std::string& name,
                                std::string_view suffix) {
  if (name.size() < suffix.size() + 2 || name.front() != 'v' ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return 0;
  }
  const char* first = name.data() + 1;
  const char* last = name.data() + name.size() - suffix.size();
  if (*first == '0') return 0;
  std::uint32_t v = 0;
  auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || ptr != last) return 0;
  return v;
}

std::string HostName() {
  char name[256] = {};
  if (::gethostname(name, sizeof(name) - 1) != 0 || name[0] == '\0') {
    return "host";
  }
  std::string out(name);
  for (char& c : out) {
    if (c == '/' || c == '-') c = '_';
  }
  return out;
}

// An empty temporary file younger than this may be one whose writer has
// created it but not yet locked it.
constexpr auto kUnlockedEmptyTempGrace = std::chrono::seconds(10);

// True (and the file removed) when `path` is a temporary file whose writer
// is gone (crashed or gave up). A writer locks the file before it writes a
// byte and keeps the lock until the file is linked and unlinked, so an
// unlocked file with content is abandoned.
bool RemoveIfAbandoned(const std::string& path) {
  FileDescriptor fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW));
  if (fd.get() < 0) return false;
  if (::flock(fd.get(), LOCK_EX | LOCK_NB) != 0) return false;  // being written
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) return false;
  if (st.st_size == 0) {
    const auto modified =
        std::chrono::system_clock::from_time_t(st.st_mtim.tv_sec);
    if (std::chrono::system_clock::now() - modified < kUnlockedEmptyTempGrace) {
      return false;
    }
  }
  return ::unlink(path.c_str()) == 0;
}

}  // namespace

DirectoryCalibrationStore::DirectoryCalibrationStore(std::string dir,
                                                     Options options)
    : dir_(std::move(dir)),
      options_(std::move(options)),
      fs_(options_.file_system ? *options_.file_system : FileSystem::System()) {
}

grpc::Status DirectoryCalibrationStore::SyncDirectory(const std::string& path) {
  FileDescriptor fd(fs_.Open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC, 0));
  if (fd.get() < 0) return Internal(ErrnoText("open", path));
  if (fs_.Fsync(fd.get(), path) != 0) return Internal(ErrnoText("fsync", path));
  return grpc::Status::OK;
}

grpc::Status DirectoryCalibrationStore::Open(
    const std::string& dir,
    const Options& options,
    std::unique_ptr<DirectoryCalibrationStore>* out) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    return Internal("calibration store dir:" + dir +
                    ": cannot create it: " + ec.message());
  }
  if (!fs::is_directory(dir, ec)) {
    return Internal("calibration store dir:" + dir + ": not a directory");
  }
  if (::access(dir.c_str(), R_OK | W_OK | X_OK) != 0) {
    return Internal("calibration store " + ErrnoText("access", "dir:" + dir));
  }
  std::unique_ptr<DirectoryCalibrationStore> store(
      new DirectoryCalibrationStore(dir, options));
  {
    std::lock_guard<std::mutex> lock(store->write_mu_);
    store->ScanAll(&store->report_);
  }
  spdlog::info("calibration store dir:{}: loaded {} versions, skipped {}",
               dir,
               store->report_.loaded,
               store->report_.problems.size());
  if (options.metrics.up) options.metrics.up->Set(1);
  if (options.rescan_interval.count() > 0) {
    store->rescanner_ = std::thread([s = store.get()] { s->RescanLoop(); });
  }
  *out = std::move(store);
  return grpc::Status::OK;
}

DirectoryCalibrationStore::~DirectoryCalibrationStore() {
  {
    std::lock_guard<std::mutex> lock(stop_mu_);
    stop_ = true;
  }
  stop_cv_.notify_all();
  if (rescanner_.joinable()) rescanner_.join();
}

void DirectoryCalibrationStore::RescanLoop() {
  std::unique_lock<std::mutex> lock(stop_mu_);
  while (!stop_cv_.wait_for(
      lock, options_.rescan_interval, [this] { return stop_; })) {
    lock.unlock();
    Rescan();
    lock.lock();
  }
}

void DirectoryCalibrationStore::Rescan() {
  bool changed = false;
  {
    std::lock_guard<std::mutex> lock(write_mu_);
    LoadReport ignored;
    changed = ScanAll(&ignored);
  }
  if (changed) NotifyObserver();
}

void DirectoryCalibrationStore::RefreshOnMiss(const std::string& id) const {
  bool changed = false;
  {
    std::lock_guard<std::mutex> lock(write_mu_);
    LoadReport ignored;
    changed = SnapshotReplace(id, ScanId(id, &ignored).live);
  }
  if (changed) NotifyObserver();
}

std::string DirectoryCalibrationStore::PathFor(const std::string& id,
                                               std::uint32_t version) const {
  return dir_ + "/" + id + "/" + VersionFileName(version);
}

bool DirectoryCalibrationStore::ScanAll(LoadReport* report) {
  std::map<std::string, Versions> all;
  std::error_code ec;
  for (const fs::directory_entry& id_dir : fs::directory_iterator(dir_, ec)) {
    const std::string id = id_dir.path().filename().string();
    std::error_code kind;
    if (!id_dir.is_directory(kind) || !wire::IsValidCalibrationId(id)) {
      if (id.front() == '.') continue;  // hidden: not ours
      report->problems.push_back("skipping " + id_dir.path().string() +
                                 ": not a calibration id directory");
      spdlog::warn("calibration store: {}", report->problems.back());
      continue;
    }
    IdScan scan = ScanId(id, report);
    report->loaded += static_cast<int>(scan.live.size());
    if (!scan.live.empty()) all[id] = std::move(scan.live);
  }
  if (ec) {
    report->problems.push_back("cannot list " + dir_ + ": " + ec.message());
    spdlog::error("calibration store: {}", report->problems.back());
    return false;  // keep what is cached rather than forget everything
  }
  return SnapshotReplaceAll(std::move(all));
}

DirectoryCalibrationStore::IdScan DirectoryCalibrationStore::ScanId(
    const std::string& id, LoadReport* report) const {
  IdScan scan;
  auto problem = [report](std::string text) {
    spdlog::warn("calibration store: {}", text);
    report->problems.push_back(std::move(text));
  };
  const std::string id_dir = dir_ + "/" + id;
  std::map<std::uint32_t, std::string> files;  // version -> path
  std::set<std::uint32_t> tombstones;
  std::error_code ec;
  for (const fs::directory_entry& file : fs::directory_iterator(id_dir, ec)) {
    const std::string name = file.path().filename().string();
    const std::string path = file.path().string();
    if (name.front() == '.' && name.find(kTempMarker) != std::string::npos) {
      if (RemoveIfAbandoned(path)) {
        spdlog::warn("calibration store: removed unfinished write {}", path);
        ++report->removed_temp_files;
      }
      continue;
    }
    if (name == kLegacyLastVersionFile) {
      std::ifstream in(path);
      std::uint64_t last = 0;
      if (!(in >> last) || last == 0 || last > UINT32_MAX) {
        problem("skipping " + path + ": not a version number");
      } else {
        scan.highest = std::max(scan.highest, static_cast<std::uint32_t>(last));
      }
      continue;
    }
    if (const std::uint32_t v = ParseNumberedName(name, kTombstoneSuffix)) {
      tombstones.insert(v);
      scan.highest = std::max(scan.highest, v);
      continue;
    }
    const std::uint32_t version = ParseNumberedName(name, kVersionSuffix);
    std::error_code kind;
    if (version == 0 || !file.is_regular_file(kind)) {
      problem("skipping " + path + ": not a v<version>.pb file");
      continue;
    }
    // Never reuse the number of a file on disk, even a corrupt one (it stays
    // for inspection).
    scan.highest = std::max(scan.highest, version);
    files[version] = path;
  }
  if (ec && ec != std::errc::no_such_file_or_directory) {
    problem("cannot list " + id_dir + ": " + ec.message());
  }
  for (const auto& [version, path] : files) {
    if (tombstones.count(version)) {
      // A delete that stopped between its tombstone and the unlink.
      ::unlink(path.c_str());
      continue;
    }
    Entry entry;
    if (SnapshotFind(id, version, &entry)) {  // files are never rewritten
      scan.live[version] = std::move(entry);
      continue;
    }
    std::error_code size_ec;
    const std::uintmax_t size = fs::file_size(path, size_ec);
    if (size_ec || size > kMaxCalibrationFileBytes) {
      problem("skipping " + path + ": unreadable or larger than " +
              std::to_string(kMaxCalibrationFileBytes) + " bytes");
      continue;
    }
    std::ifstream in(path, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    if (!in) {
      problem("skipping " + path + ": unreadable");
      continue;
    }
    grpc::Status decoded =
        DecodeStoredCalibration(bytes.str(), id, version, &entry);
    if (!decoded.ok()) {
      problem("skipping " + path + ": " + decoded.error_message());
      continue;
    }
    scan.live[version] = std::move(entry);
  }
  return scan;
}

grpc::Status DirectoryCalibrationStore::CreateOnce(
    const std::string& id_dir,
    const std::string& final_name,
    const std::string& bytes) {
  static const std::string host = HostName();
  const std::string final_path = id_dir + "/" + final_name;
  const std::string temp_path =
      id_dir + "/." + final_name + std::string(kTempMarker) + host + "-" +
      std::to_string(::getpid()) + "-" + std::to_string(++temp_counter_);
  FileDescriptor fd(
      fs_.Open(temp_path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644));
  if (fd.get() < 0) return Internal(ErrnoText("create", temp_path));
  // Held until this function returns: a scan of another process sees the
  // file is being written and leaves it alone.
  if (::flock(fd.get(), LOCK_EX) != 0) {
    grpc::Status s = Internal(ErrnoText("flock", temp_path));
    fs_.Unlink(temp_path);
    return s;
  }
  auto fail = [this, &temp_path](const std::string& what) {
    grpc::Status s = Internal(ErrnoText(what, temp_path));
    fs_.Unlink(temp_path);
    return s;
  };
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = fs_.Write(
        fd.get(), temp_path, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return fail("write");
    written += static_cast<std::size_t>(n);
  }
  if (fs_.Fsync(fd.get(), temp_path) != 0) return fail("fsync");
  if (before_link_hook_) before_link_hook_(temp_path);
  if (fs_.Link(temp_path, final_path) != 0) {
    const int link_errno = errno;
    struct stat st {};
    // Over NFS a retransmitted LINK can report an error for a link that was
    // made; the link count tells.
    const bool made = ::stat(temp_path.c_str(), &st) == 0 && st.st_nlink == 2;
    if (!made) {
      fs_.Unlink(temp_path);
      if (link_errno == EEXIST) {
        return grpc::Status(grpc::StatusCode::ALREADY_EXISTS, final_path);
      }
      errno = link_errno;
      return Internal(ErrnoText("link", final_path));
    }
  }
  fs_.Unlink(temp_path);
  return SyncDirectory(id_dir);
}

grpc::Status DirectoryCalibrationStore::Insert(v1::Calibration* calibration,
                                               CalibrationData* data) {
  const auto start = std::chrono::steady_clock::now();
  const std::string& id = calibration->id();
  const std::string id_dir = dir_ + "/" + id;
  std::lock_guard<std::mutex> lock(write_mu_);
  if (fs_.Mkdir(id_dir, 0755) == 0) {
    grpc::Status s = SyncDirectory(dir_);
    if (!s.ok()) return s;
  } else if (errno != EEXIST) {
    return Internal(ErrnoText("mkdir", id_dir));
  }
  for (int attempt = 0; attempt < kMaxPutAttempts; ++attempt) {
    LoadReport ignored;
    IdScan scan = ScanId(id, &ignored);
    if (scan.highest == UINT32_MAX) {
      return grpc::Status(
          grpc::StatusCode::RESOURCE_EXHAUSTED,
          "calibration \"" + id + "\": every version number is used");
    }
    const std::uint32_t version = scan.highest + 1;
    calibration->set_version(version);
    calibration->set_create_time_ns(NowUnixNs());
    data->version = static_cast<int>(version);
    std::string bytes;
    if (!calibration->SerializeToString(&bytes)) {
      return Internal("calibration: serialization failed");
    }
    grpc::Status made = CreateOnce(id_dir, VersionFileName(version), bytes);
    if (made.error_code() == grpc::StatusCode::ALREADY_EXISTS) continue;
    if (!made.ok()) {
      spdlog::error("calibration store: write of {} v{} failed: {}",
                    id,
                    version,
                    made.error_message());
      return made;
    }
    SnapshotReplace(id, std::move(scan.live));
    if (options_.metrics.write_seconds) {
      options_.metrics.write_seconds->Observe(
          std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                        start)
              .count());
    }
    return grpc::Status::OK;
  }
  return grpc::Status(grpc::StatusCode::ABORTED,
                      "calibration \"" + id +
                          "\": " + std::to_string(kMaxPutAttempts) +
                          " version numbers in a row were taken by other "
                          "writers of " +
                          description() + "; try again");
}

grpc::Status DirectoryCalibrationStore::Remove(
    const std::string& id,
    const std::vector<std::uint32_t>& versions,
    std::uint32_t* deleted) {
  const auto start = std::chrono::steady_clock::now();
  const std::string id_dir = dir_ + "/" + id;
  std::lock_guard<std::mutex> lock(write_mu_);
  // Tombstones first and durable, so no crash or restart can hand a deleted
  // number out again; then the files.
  std::vector<std::uint32_t> ours;
  for (std::uint32_t v : versions) {
    const std::string tombstone = id_dir + "/" + TombstoneName(v);
    FileDescriptor fd(
        fs_.Open(tombstone, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644));
    if (fd.get() >= 0) {
      ours.push_back(v);
    } else if (errno != EEXIST) {  // EEXIST: another process deleted it
      grpc::Status failed = Internal(ErrnoText("create", tombstone));
      for (std::uint32_t mine : ours)
        fs_.Unlink(id_dir + "/" + TombstoneName(mine));
      return failed;
    }
  }
  grpc::Status synced = SyncDirectory(id_dir);
  if (!synced.ok()) {
    // Not durable, so not done: the versions stay (a scan would otherwise
    // take the tombstones as deletes).
    for (std::uint32_t v : ours) fs_.Unlink(id_dir + "/" + TombstoneName(v));
    return synced;
  }
  for (std::uint32_t v : versions) {
    const std::string path = PathFor(id, v);
    if (fs_.Unlink(path) != 0 && errno != ENOENT) {
      return Internal(ErrnoText("unlink", path));
    }
  }
  *deleted = static_cast<std::uint32_t>(ours.size());
  grpc::Status done = SyncDirectory(id_dir);
  if (done.ok() && options_.metrics.write_seconds) {
    options_.metrics.write_seconds->Observe(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count());
  }
  return done;
}

void DirectoryCalibrationStore::SetBeforeLinkHookForTest(
    std::function<void(const std::string&)> hook) {
  std::lock_guard<std::mutex> lock(write_mu_);
  before_link_hook_ = std::move(hook);
}

}  // namespace tof::server
