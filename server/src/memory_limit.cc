#include "tof/server/memory_limit.h"

#include <charconv>
#include <fstream>
#include <optional>
#include <sstream>
#include <vector>

namespace tof::server {
namespace {

// cgroup v1 reports "no limit" as the largest page-aligned int64.
constexpr std::uint64_t kNoLimitAbove = std::uint64_t{1} << 60;

std::optional<std::string> ReadFirstLine(const std::string& path) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  std::string line;
  std::getline(in, line);
  return line;
}

std::optional<std::uint64_t> ParseBytes(const std::string& text) {
  std::uint64_t value = 0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr == begin) return std::nullopt;
  return value;
}

// The cgroup path of this process for cgroup v2 ("0::/path") or for the
// v1 memory controller ("N:...memory...:/path").
std::optional<std::string> CgroupPath(const std::string& root, bool v2) {
  std::ifstream in(root + "proc/self/cgroup");
  std::string line;
  while (std::getline(in, line)) {
    const auto first = line.find(':');
    const auto second = line.find(':', first + 1);
    if (first == std::string::npos || second == std::string::npos) continue;
    const std::string controllers = line.substr(first + 1, second - first - 1);
    const std::string path = line.substr(second + 1);
    if (v2 && line.compare(0, first, "0") == 0 && controllers.empty()) {
      return path;
    }
    if (!v2) {
      std::stringstream list(controllers);
      std::string controller;
      while (std::getline(list, controller, ',')) {
        if (controller == "memory") return path;
      }
    }
  }
  return std::nullopt;
}

// Tightens *best with `file` under `mount`, along `path` and its ancestors.
void TightenAlong(const std::string& mount,
                  const std::string& path,
                  const std::string& file,
                  const std::string& label,
                  std::optional<MemoryLimit>* best) {
  std::string p = path;
  while (true) {
    const std::string dir = p.empty() || p == "/" ? mount : mount + p;
    if (std::optional<std::string> text = ReadFirstLine(dir + "/" + file)) {
      const std::optional<std::uint64_t> bytes = ParseBytes(*text);
      if (bytes && *bytes > 0 && *bytes < kNoLimitAbove &&
          (!*best || *bytes < (*best)->bytes)) {
        *best = MemoryLimit{*bytes, dir + "/" + file + " (" + label + ")"};
      }
    }
    if (p.empty() || p == "/") break;
    const auto slash = p.find_last_of('/');
    p = slash == 0 || slash == std::string::npos ? "/" : p.substr(0, slash);
  }
}

std::optional<std::uint64_t> MemTotalBytes(const std::string& root) {
  std::ifstream in(root + "proc/meminfo");
  std::string key;
  std::uint64_t kib = 0;
  std::string unit;
  while (in >> key >> kib >> unit) {
    if (key == "MemTotal:") return kib * 1024;
  }
  return std::nullopt;
}

}  // namespace

StatusOr<MemoryLimit> DetectMemoryLimit(const std::string& root_dir) {
  const std::string root =
      root_dir.empty() || root_dir.back() == '/' ? root_dir : root_dir + "/";
  std::optional<MemoryLimit> best;
  if (const std::optional<std::uint64_t> total = MemTotalBytes(root)) {
    best = MemoryLimit{*total, root + "proc/meminfo MemTotal"};
  }
  if (const std::optional<std::string> path = CgroupPath(root, /*v2=*/true)) {
    TightenAlong(
        root + "sys/fs/cgroup", *path, "memory.max", "cgroup v2", &best);
  }
  if (const std::optional<std::string> path = CgroupPath(root, /*v2=*/false)) {
    TightenAlong(root + "sys/fs/cgroup/memory",
                 *path,
                 "memory.limit_in_bytes",
                 "cgroup v1",
                 &best);
  }
  if (!best) {
    return InvalidArgument(
        "memory limit: none of " + root + "sys/fs/cgroup/memory.max, " + root +
        "sys/fs/cgroup/memory/memory.limit_in_bytes and " + root +
        "proc/meminfo MemTotal gives one; set --max-in-flight-bytes and "
        "--max-streams");
  }
  return *best;
}

}  // namespace tof::server
