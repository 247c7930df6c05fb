#pragma once
// The memory this process may use, from which the admission defaults
// (--max-in-flight-bytes, --max-streams) are derived: the tightest of
//   - cgroup v2: memory.max of the process's cgroup and of every ancestor
//     up to the mount, /sys/fs/cgroup (the value "max" is no limit);
//   - cgroup v1: memory.limit_in_bytes of the memory controller's cgroup
//     and its ancestors, /sys/fs/cgroup/memory (values of 2^60 bytes or
//     more mean no limit);
//   - /proc/meminfo MemTotal (the machine's RAM; a cgroup limit above it
//     changes nothing).
// The cgroup path comes from /proc/self/cgroup ("0::/path" for v2,
// "N:memory:/path" for v1); in a container with its own cgroup namespace
// it is "/", so the limit is read at the mount itself.

#include <cstdint>
#include <string>

#include "tof/status.h"

namespace tof::server {

struct MemoryLimit {
  std::uint64_t bytes = 0;
  // Which file gave `bytes`, e.g. "/sys/fs/cgroup/memory.max (cgroup v2)"
  // or "/proc/meminfo MemTotal".
  std::string source;
};

// Reads the files above under `root` ("/" for the real ones; tests pass a
// directory holding a fake proc/ and sys/ tree). Errors: none of them
// gives a usable number (the message lists what was tried).
StatusOr<MemoryLimit> DetectMemoryLimit(const std::string& root = "/");

}  // namespace tof::server
