#include "tof/client/load_options.h"

#include <cmath>

#include "tof/client/target_policy.h"

namespace tof::client {

Status ValidateLoadOptions(const LoadOptions& o) {
  if (o.streams < 1 || o.streams > kMaxLoadStreams) {
    return InvalidArgument("--streams " + std::to_string(o.streams) +
                           " is not in [1, " + std::to_string(kMaxLoadStreams) +
                           "]");
  }
  if (!std::isfinite(o.rate_hz) || o.rate_hz < 0 ||
      o.rate_hz > kMaxLoadRateHz) {
    return InvalidArgument("--rate-hz must be in [0, " +
                           std::to_string(static_cast<int>(kMaxLoadRateHz)) +
                           "] (0 = unthrottled)");
  }
  if (!(o.duration_s > 0) || o.duration_s > kMaxLoadDurationS) {
    return InvalidArgument("--duration-s must be in (0, " +
                           std::to_string(static_cast<int>(kMaxLoadDurationS)) +
                           "]");
  }
  if (o.frames_per_stream > kMaxLoadFrames ||
      o.frames_per_stream * static_cast<std::uint64_t>(o.streams) >
          kMaxLoadFrames) {
    return InvalidArgument("--frames x --streams exceeds " +
                           std::to_string(kMaxLoadFrames) + " frames in total");
  }
  if (o.frames_per_stream == 0 && o.rate_hz > 0 &&
      o.rate_hz * o.duration_s * o.streams >
          static_cast<double>(kMaxLoadFrames)) {
    return InvalidArgument("--rate-hz x --duration-s x --streams exceeds " +
                           std::to_string(kMaxLoadFrames) + " frames in total");
  }
  if (o.prerender < 1 || o.prerender > kMaxPrerenderedFrames) {
    return InvalidArgument("--prerender " + std::to_string(o.prerender) +
                           " is not in [1, " +
                           std::to_string(kMaxPrerenderedFrames) + "]");
  }
  return CheckLoadTestTarget(o.target, o.allow_remote_test_host);
}

}  // namespace tof::client
