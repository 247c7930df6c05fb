#pragma once
// Bounds of a tof-loadgen run. A load test is always bounded in both time
// and frame count, and aimed only at loopback (or, with
// allow_remote_test_host, a private/test-range host: target_policy.h).

#include <cstdint>
#include <string>

#include "tof/status.h"

namespace tof::client {

inline constexpr int kMaxLoadStreams = 64;
inline constexpr double kMaxLoadDurationS = 600.0;          // hard cap
inline constexpr std::uint64_t kMaxLoadFrames = 1'000'000;  // all streams
inline constexpr int kMaxPrerenderedFrames = 64;            // per stream
inline constexpr double kMaxLoadRateHz = 10'000.0;          // per stream

struct LoadOptions {
  std::string target = "127.0.0.1:50051";
  bool allow_remote_test_host = false;
  int streams = 1;     // [1, kMaxLoadStreams]
  double rate_hz = 0;  // per stream; 0 = unthrottled
  // Unanswered frames per stream at most (closed-loop window); 0 = none, so
  // an unthrottled stream is bounded only by gRPC flow control and queues
  // deep (latency then measures the queue, not the server).
  std::uint32_t max_in_flight = 4;
  std::uint64_t frames_per_stream = 0;  // 0 = until duration_s
  // Seconds of sending; frames already sent are then awaited. With
  // frames_per_stream > 0 this is still the upper bound.
  double duration_s = 10.0;  // (0, kMaxLoadDurationS]
  int prerender = 4;         // distinct frames per stream, cycled
};

// Errors (INVALID_ARGUMENT naming the flag, or the target policy's
// FAILED_PRECONDITION): any bound above violated, streams x frames over
// kMaxLoadFrames, a non-loopback target without the opt-in.
Status ValidateLoadOptions(const LoadOptions& options);

}  // namespace tof::client
