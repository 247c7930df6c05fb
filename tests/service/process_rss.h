#pragma once
// The resident set size of a process (VmRSS in /proc/<pid>/status), and a
// thread that samples it to keep the peak.

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <fstream>
#include <string>
#include <thread>

namespace tof::testing {

// VmRSS of `pid` in bytes; -1 when it cannot be read (no such process).
inline std::int64_t VmRssBytes(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      std::int64_t kib = 0;
      in >> kib;
      return kib * 1024;
    }
    std::string rest;
    std::getline(in, rest);
  }
  return -1;
}

inline double Mebibytes(std::int64_t bytes) {
  return static_cast<double>(bytes) / (1024.0 * 1024.0);
}

// Samples VmRSS of `pid` every `period` from construction to destruction.
class RssSampler final {
 public:
  explicit RssSampler(
      pid_t pid,
      std::chrono::milliseconds period = std::chrono::milliseconds(20))
      : pid_(pid), thread_([this, period] {
          while (!stop_.load()) {
            const std::int64_t rss = VmRssBytes(pid_);
            if (rss > peak_.load()) peak_.store(rss);
            std::this_thread::sleep_for(period);
          }
        }) {}
  ~RssSampler() {
    stop_.store(true);
    thread_.join();
  }
  RssSampler(const RssSampler&) = delete;
  RssSampler& operator=(const RssSampler&) = delete;

  std::int64_t peak_bytes() const { return peak_.load(); }
  std::int64_t now_bytes() const { return VmRssBytes(pid_); }

 private:
  const pid_t pid_;
  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> peak_{-1};
  std::thread thread_;
};

}  // namespace tof::testing
