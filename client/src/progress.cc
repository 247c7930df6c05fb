#include "tof/client/progress.h"

#include <unistd.h>

#include <algorithm>

namespace tof::client {

std::string ProgressBar(std::uint64_t done, std::uint64_t total, int width) {
  width = std::max(1, width);
  const double fraction =
      total == 0
          ? 1.0
          : std::min(1.0,
                     static_cast<double>(done) / static_cast<double>(total));
  const int filled = static_cast<int>(fraction * width + 1e-9);
  std::string out = "[";
  out.append(filled, '#');
  out.append(width - filled, '-');
  out += "] " + std::to_string(done) + "/" + std::to_string(total);
  return out;
}

ProgressLine::ProgressLine(Mode mode, std::FILE* out, double pipe_interval_s)
    : out_(out), interval_s_(pipe_interval_s) {
  tty_ = isatty(fileno(out)) != 0;
  enabled_ = mode == Mode::kAlways || (mode == Mode::kAuto && tty_);
  if (tty_) interval_s_ = 0.1;
}

void ProgressLine::Update(const std::string& text, bool force) {
  if (!enabled_) return;
  std::lock_guard lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  if (!force && drawn_ &&
      std::chrono::duration<double>(now - last_).count() < interval_s_) {
    return;
  }
  last_ = now;
  if (tty_) {
    std::string line = "\r" + text;
    if (text.size() < last_width_) line.append(last_width_ - text.size(), ' ');
    last_width_ = text.size();
    std::fputs(line.c_str(), out_);
  } else {
    std::fputs((text + "\n").c_str(), out_);
  }
  std::fflush(out_);
  drawn_ = true;
}

void ProgressLine::Finish() {
  std::lock_guard lock(mutex_);
  if (enabled_ && tty_ && drawn_) {
    std::fputs("\n", out_);
    std::fflush(out_);
  }
  drawn_ = false;
  enabled_ = false;
}

}  // namespace tof::client
