#pragma once
// A request to stop work that is already running: one thread calls Cancel()
// (e.g. when the client of the frame went away), the worker polls
// cancelled() at points where stopping leaves nothing half-written and
// returns StatusCode::kCancelled. Pipeline::Run polls it before each block
// of macro-pixels and before each pixel's Cadzow denoising or estimation
// on the per-pixel path, so a cancelled frame stops within about one block
// (1,024 macro-pixels, under a millisecond at the default settings) or one
// pixel's Cadzow iterations. Thread-safe; never reset.

#include <atomic>

#include "tof/status.h"

namespace tof {

class Cancellation final {
 public:
  void Cancel() { cancelled_.store(true, std::memory_order_relaxed); }
  bool cancelled() const { return cancelled_.load(std::memory_order_relaxed); }

 private:
  std::atomic<bool> cancelled_{false};
};

// True when `c` is set and cancelled (null: never cancelled).
inline bool IsCancelled(const Cancellation* c) {
  return c != nullptr && c->cancelled();
}

// CANCELLED once `c` is cancelled, else OK: what a frame's work returns at
// a point where it polls.
inline Status CheckCancelled(const Cancellation* c) {
  return IsCancelled(c) ? Cancelled("frame: cancelled while it ran")
                        : Status::Ok();
}

}  // namespace tof
