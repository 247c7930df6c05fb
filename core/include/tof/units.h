#pragma once
// Physical constants and the depth <-> delay <-> phase relations (paper eq. 1).
// Everything in SI: metres, seconds, hertz, radians.

#include <cmath>
#include <numbers>

namespace tof {

inline constexpr double kSpeedOfLightMps = 299'792'458.0;
inline constexpr double kDefaultBaseFrequencyHz = 4.0e6;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Round-trip delay t = 2 d / c of a path at depth d.
constexpr double DepthToDelay(double depth_m) {
  return 2.0 * depth_m / kSpeedOfLightMps;
}
constexpr double DelayToDepth(double delay_s) {
  return 0.5 * kSpeedOfLightMps * delay_s;
}
// Phase phi = 2 pi f t accumulated at modulation frequency f (eq. 1).
constexpr double DelayToPhase(double delay_s, double frequency_hz) {
  return kTwoPi * frequency_hz * delay_s;
}
// d = c phi / (4 pi f) (eq. 1); phi is not wrapped here.
constexpr double PhaseToDepth(double phase_rad, double frequency_hz) {
  return kSpeedOfLightMps * phase_rad / (2.0 * kTwoPi * frequency_hz);
}
// Largest depth measured without phase wrapping at frequency f: c / (2 f).
// 37.47 m at 4 MHz.
constexpr double UnambiguousRange(double frequency_hz) {
  return kSpeedOfLightMps / (2.0 * frequency_hz);
}
// A depth folded into [0, range_m) (range_m > 0), the range the phase of the
// base frequency can tell apart.
inline double WrapDepth(double depth_m, double range_m) {
  double w = std::fmod(depth_m, range_m);
  if (w < 0.0) w += range_m;
  if (w >= range_m) w = 0.0;  // fmod rounding at the top edge
  return w;
}

}  // namespace tof
