#include "tof/server/calibration_store.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <spdlog/spdlog.h>

#include "tof/server/grpc_status.h"
#include "tof/wire/array_codec.h"
#include "tof/wire/calibration_codec.h"

namespace tof::server {
namespace {

namespace fs = std::filesystem;

// Largest calibration file the loader reads (a 256-harmonic plan with both
// compensation matrices is ~2 MiB).
constexpr std::uintmax_t kMaxCalibrationFileBytes = 256ull * 1024 * 1024;
constexpr std::string_view kTempMarker = ".tmp";

std::string ErrnoText(const std::string& what, const std::string& path) {
  return what + " " + path + ": " + std::strerror(errno);
}

grpc::Status FsyncPath(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) {
    return grpc::Status(grpc::StatusCode::INTERNAL, ErrnoText("open", path));
  }
  const int rc = ::fsync(fd);
  const int saved = errno;
  ::close(fd);
  if (rc != 0) {
    errno = saved;
    return grpc::Status(grpc::StatusCode::INTERNAL, ErrnoText("fsync", path));
  }
  return grpc::Status::OK;
}

grpc::Status FsyncDirectory(const std::string& path) {
  return FsyncPath(path, O_RDONLY | O_DIRECTORY);
}

// The file in an id's directory that keeps its highest version ever (Delete).
constexpr char kLastVersionFile[] = "last_version";

std::string VersionFileName(std::uint32_t version) {
  return "v" + std::to_string(version) + ".pb";
}

// "v12.pb" -> 12; 0 when the name has another form.
std::uint32_t ParseVersionFileName(const std::string& name) {
  if (name.size() < 5 || name.front() != 'v' ||
      name.compare(name.size() - 3, 3, ".pb") != 0) {
    return 0;
  }
  const char* first = name.data() + 1;
  const char* last = name.data() + name.size() - 3;
  if (first == last || *first == '0') return 0;
  std::uint32_t v = 0;
  auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || ptr != last) return 0;
  return v;
}

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

v1::CalibrationSummary Summarize(const v1::Calibration& c) {
  v1::CalibrationSummary s;
  s.set_id(c.id());
  s.set_version(c.version());
  s.set_sensor_id(c.sensor_id());
  s.set_create_time_ns(c.create_time_ns());
  s.set_has_irf_gains(!wire::IsAbsent(c.irf_gains()));
  s.set_has_compensation(!wire::IsAbsent(c.compensation()));
  s.set_has_pdf_compensation(!wire::IsAbsent(c.pdf_compensation()));
  return s;
}

grpc::Status CheckId(const std::string& id, const char* field) {
  Status s = wire::ValidateCalibrationId(id, field);
  return s.ok() ? grpc::Status::OK
                : grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, s.message());
}

}  // namespace

grpc::Status CalibrationStore::Open(const std::string& dir,
                                    std::unique_ptr<CalibrationStore>* out) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    return grpc::Status(grpc::StatusCode::INTERNAL,
                        "calibration store: cannot create " + dir + ": " +
                            ec.message());
  }
  if (!fs::is_directory(dir, ec)) {
    return grpc::Status(grpc::StatusCode::INTERNAL,
                        "calibration store: " + dir + " is not a directory");
  }
  std::unique_ptr<CalibrationStore> store(new CalibrationStore(dir));
  store->Load();
  *out = std::move(store);
  return grpc::Status::OK;
}

void CalibrationStore::Load() {
  std::error_code ec;
  auto problem = [this](std::string text) {
    spdlog::error("calibration store: {}", text);
    report_.problems.push_back(std::move(text));
  };
  for (const fs::directory_entry& id_dir : fs::directory_iterator(dir_, ec)) {
    const std::string id = id_dir.path().filename().string();
    if (!id_dir.is_directory()) {
      problem("skipping " + id_dir.path().string() + ": not a directory");
      continue;
    }
    if (!wire::IsValidCalibrationId(id)) {
      problem("skipping " + id_dir.path().string() +
              ": not a valid calibration id");
      continue;
    }
    std::error_code inner;
    for (const fs::directory_entry& file :
         fs::directory_iterator(id_dir.path(), inner)) {
      const std::string name = file.path().filename().string();
      const std::string path = file.path().string();
      if (name.front() == '.' && name.find(kTempMarker) != std::string::npos) {
        std::error_code rm;
        fs::remove(file.path(), rm);
        spdlog::warn("calibration store: removed unfinished write {}", path);
        ++report_.removed_temp_files;
        continue;
      }
      if (name == kLastVersionFile) {
        std::ifstream in(path);
        std::uint64_t last = 0;
        if (!(in >> last) || last == 0 || last > UINT32_MAX) {
          problem("skipping " + path + ": not a version number");
        } else {
          last_version_[id] =
              std::max(last_version_[id], static_cast<std::uint32_t>(last));
        }
        continue;
      }
      const std::uint32_t version = ParseVersionFileName(name);
      if (version == 0 || !file.is_regular_file()) {
        problem("skipping " + path + ": not a v<version>.pb file");
        continue;
      }
      // Never reuse the number of a file on disk, even a corrupt one (it
      // stays for inspection).
      last_version_[id] = std::max(last_version_[id], version);
      const std::uintmax_t size = file.file_size(inner);
      if (inner || size > kMaxCalibrationFileBytes) {
        problem("skipping " + path + ": unreadable or larger than " +
                std::to_string(kMaxCalibrationFileBytes) + " bytes");
        inner.clear();
        continue;
      }
      std::ifstream in(path, std::ios::binary);
      std::ostringstream bytes;
      bytes << in.rdbuf();
      auto proto = std::make_shared<v1::Calibration>();
      if (!in || !proto->ParseFromString(bytes.str())) {
        problem("skipping " + path + ": corrupt (not a tof.v1.Calibration)");
        continue;
      }
      if (proto->id() != id || proto->version() != version) {
        problem("skipping " + path + ": holds id \"" + proto->id() +
                "\" version " + std::to_string(proto->version()) +
                ", which does not match its path");
        continue;
      }
      StatusOr<CalibrationData> data = wire::CalibrationFromProto(*proto);
      if (!data.ok()) {
        problem("skipping " + path + ": invalid: " + data.status().message());
        continue;
      }
      entries_[id][version] = Entry{
          proto, std::make_shared<const CalibrationData>(std::move(data).value())};
      ++report_.loaded;
    }
    if (inner) problem("cannot list " + id_dir.path().string() + ": " + inner.message());
  }
  if (ec) problem("cannot list " + dir_ + ": " + ec.message());
  spdlog::info("calibration store {}: loaded {} versions of {} ids, skipped {}",
               dir_, report_.loaded, entries_.size(), report_.problems.size());
}

std::string CalibrationStore::PathFor(const std::string& id,
                                      std::uint32_t version) const {
  return dir_ + "/" + id + "/" + VersionFileName(version);
}

grpc::Status CalibrationStore::WriteDurably(const std::string& id,
                                            const std::string& file_name,
                                            const std::string& bytes) {
  const std::string id_dir = dir_ + "/" + id;
  if (::mkdir(id_dir.c_str(), 0755) == 0) {
    grpc::Status s = FsyncDirectory(dir_);
    if (!s.ok()) return s;
  } else if (errno != EEXIST) {
    return grpc::Status(grpc::StatusCode::INTERNAL, ErrnoText("mkdir", id_dir));
  }
  const std::string final_path = id_dir + "/" + file_name;
  const std::string temp_path = id_dir + "/." + file_name +
                                std::string(kTempMarker) + "-" +
                                std::to_string(::getpid()) + "-" +
                                std::to_string(++temp_counter_);
  const int fd =
      ::open(temp_path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    return grpc::Status(grpc::StatusCode::INTERNAL, ErrnoText("create", temp_path));
  }
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      grpc::Status s(grpc::StatusCode::INTERNAL, ErrnoText("write", temp_path));
      ::close(fd);
      ::unlink(temp_path.c_str());
      return s;
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    grpc::Status s(grpc::StatusCode::INTERNAL, ErrnoText("fsync", temp_path));
    ::close(fd);
    ::unlink(temp_path.c_str());
    return s;
  }
  ::close(fd);
  if (before_rename_hook_) before_rename_hook_(temp_path);
  if (::rename(temp_path.c_str(), final_path.c_str()) != 0) {
    grpc::Status s(grpc::StatusCode::INTERNAL, ErrnoText("rename", temp_path));
    ::unlink(temp_path.c_str());
    return s;
  }
  return FsyncDirectory(id_dir);
}

grpc::Status CalibrationStore::Put(v1::Calibration calibration, Entry* out) {
  grpc::Status id_ok = CheckId(calibration.id(), "calibration.id");
  if (!id_ok.ok()) return id_ok;
  StatusOr<CalibrationData> data = wire::CalibrationFromProto(calibration);
  if (!data.ok()) return ToGrpcStatus(data.status());

  std::lock_guard<std::mutex> write_lock(write_mu_);
  std::uint32_t version = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    version = last_version_[calibration.id()] + 1;
  }
  calibration.set_version(version);
  calibration.set_create_time_ns(NowNs());
  data->version = static_cast<int>(version);
  std::string bytes;
  if (!calibration.SerializeToString(&bytes)) {
    return grpc::Status(grpc::StatusCode::INTERNAL,
                        "calibration: serialization failed");
  }
  grpc::Status written =
      WriteDurably(calibration.id(), VersionFileName(version), bytes);
  if (!written.ok()) {
    spdlog::error("calibration store: write of {} v{} failed: {}",
                  calibration.id(), version, written.error_message());
    return written;
  }
  Entry entry{std::make_shared<const v1::Calibration>(std::move(calibration)),
              std::make_shared<const CalibrationData>(std::move(data).value())};
  {
    std::lock_guard<std::mutex> lock(mu_);
    entries_[entry.proto->id()][version] = entry;
    last_version_[entry.proto->id()] = version;
  }
  if (out) *out = std::move(entry);
  return grpc::Status::OK;
}

grpc::Status CalibrationStore::Get(const std::string& id,
                                   std::uint32_t version,
                                   Entry* out) const {
  grpc::Status id_ok = CheckId(id, "id");
  if (!id_ok.ok()) return id_ok;
  std::lock_guard<std::mutex> lock(mu_);
  auto it = entries_.find(id);
  if (it == entries_.end() || it->second.empty()) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND,
                        "calibration \"" + id + "\" not found");
  }
  if (version == 0) {
    *out = it->second.rbegin()->second;
    return grpc::Status::OK;
  }
  auto v = it->second.find(version);
  if (v == it->second.end()) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND,
                        "calibration \"" + id + "\" has no version " +
                            std::to_string(version) + " (latest is " +
                            std::to_string(it->second.rbegin()->first) + ")");
  }
  *out = v->second;
  return grpc::Status::OK;
}

grpc::Status CalibrationStore::List(
    const std::string& id,
    std::vector<v1::CalibrationSummary>* out) const {
  if (!id.empty()) {
    grpc::Status id_ok = CheckId(id, "id");
    if (!id_ok.ok()) return id_ok;
  }
  out->clear();
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& [key, versions] : entries_) {
    if (!id.empty() && key != id) continue;
    for (const auto& [version, entry] : versions) {
      out->push_back(Summarize(*entry.proto));
    }
  }
  return grpc::Status::OK;
}

grpc::Status CalibrationStore::Delete(const std::string& id,
                                      std::uint32_t version,
                                      std::uint32_t* deleted) {
  grpc::Status id_ok = CheckId(id, "id");
  if (!id_ok.ok()) return id_ok;
  std::lock_guard<std::mutex> write_lock(write_mu_);
  std::vector<std::uint32_t> victims;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = entries_.find(id);
    if (it != entries_.end()) {
      for (const auto& [v, entry] : it->second) {
        if (version == 0 || v == version) victims.push_back(v);
      }
    }
  }
  if (victims.empty()) {
    return grpc::Status(
        grpc::StatusCode::NOT_FOUND,
        version == 0 ? "calibration \"" + id + "\" not found"
                     : "calibration \"" + id + "\" has no version " +
                           std::to_string(version));
  }
  // The id's highest version goes to disk before any file is removed, so no
  // crash or restart can hand a deleted number out again.
  std::uint32_t last = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    last = last_version_[id];
  }
  grpc::Status recorded =
      WriteDurably(id, kLastVersionFile, std::to_string(last) + "\n");
  if (!recorded.ok()) return recorded;
  std::uint32_t count = 0;
  grpc::Status result = grpc::Status::OK;
  for (std::uint32_t v : victims) {
    const std::string path = PathFor(id, v);
    if (::unlink(path.c_str()) != 0 && errno != ENOENT) {
      result = grpc::Status(grpc::StatusCode::INTERNAL, ErrnoText("unlink", path));
      break;
    }
    std::lock_guard<std::mutex> lock(mu_);
    entries_[id].erase(v);
    ++count;
  }
  const std::string id_dir = dir_ + "/" + id;
  grpc::Status synced = FsyncDirectory(id_dir);
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (entries_[id].empty()) entries_.erase(id);  // the directory keeps last_version
  }
  if (deleted) *deleted = count;
  if (!result.ok()) return result;
  return synced;
}

std::size_t CalibrationStore::version_count() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::size_t n = 0;
  for (const auto& [id, versions] : entries_) n += versions.size();
  return n;
}

void CalibrationStore::SetBeforeRenameHookForTest(
    std::function<void(const std::string&)> hook) {
  std::lock_guard<std::mutex> write_lock(write_mu_);
  before_rename_hook_ = std::move(hook);
}

}  // namespace tof::server
