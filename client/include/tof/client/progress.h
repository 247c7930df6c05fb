#pragma once
// A one-line progress display for long runs on stderr: redrawn in place
// ("\r") on a terminal, printed as separate lines at a slower cadence when
// stderr is a file or pipe (so logs stay readable), or not at all.

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>

namespace tof::client {

// "[##########----------]  50/100" for done of total, `width` cells.
std::string ProgressBar(std::uint64_t done, std::uint64_t total, int width);

class ProgressLine final {
 public:
  enum class Mode { kAuto, kAlways, kNever };
  // kAuto: in-place on a terminal, off otherwise; kAlways: in-place on a
  // terminal, one line every `pipe_interval_s` otherwise.
  explicit ProgressLine(Mode mode,
                        std::FILE* out = stderr,
                        double pipe_interval_s = 5.0);
  ~ProgressLine() { Finish(); }

  // Shows `text` if at least 0.1 s (terminal) or pipe_interval_s (pipe)
  // passed since the last update, or when `force`. Thread-safe.
  void Update(const std::string& text, bool force = false);
  // Ends the line (newline after an in-place display). Idempotent.
  void Finish();

 private:
  std::mutex mutex_;
  std::FILE* out_;
  bool enabled_ = false;
  bool tty_ = false;
  double interval_s_;
  bool drawn_ = false;
  std::size_t last_width_ = 0;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace tof::client
