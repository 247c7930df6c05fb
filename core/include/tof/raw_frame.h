#pragma once
// A raw sensor frame as the read-out delivers it: rows x cols subpixels, each
// with its tap samples, float32, interleaved per subpixel, row-major:
//   sample(r, c, k) = samples[(r * cols + c) * samples_per_subpixel + k].
//
// SampleLayout::kFourTap (4 samples per subpixel): a 2-tap pixel read in two
// subframes; subframe 1 gives taps A/B at 0 and 180 degrees, subframe 2 at
// 90 and 270 degrees, stored in the order
//   k = 0: m(0), k = 1: m(pi), k = 2: m(pi/2), k = 3: m(3pi/2).
// SampleLayout::kDifferential (2 samples per subpixel): the column readout
// outputs COL_A - COL_B per subframe:
//   k = 0: m(0) - m(pi), k = 1: m(pi/2) - m(3pi/2).
// Units are arbitrary (electrons, volts or ADC codes); the phasor inherits
// them.
//
// Samples come as float32, or as 16-bit integer ADC codes (what a capture
// gateway reads off a 12-bit sensor: half the bytes of float32, exact):
// unsigned codes of the four taps (four-tap layout), or the signed codes of
// the differential readout (differential layout; half the bytes again, and
// exactly the two differences the decode uses).

#include <cstddef>
#include <cstdint>
#include <span>

namespace tof {

enum class SampleLayout : std::uint8_t { kFourTap = 0, kDifferential = 1 };

constexpr int SamplesPerSubpixel(SampleLayout layout) {
  return layout == SampleLayout::kFourTap ? 4 : 2;
}

// A non-owning view of a raw frame. The caller keeps the samples alive.
// At most one of `samples` (float32), `codes` (uint16 four-tap ADC codes)
// and `signed_codes` (int16 differential ADC codes) is non-empty; the one
// in use is indexed as described above.
struct RawFrameView {
  int rows = 0;  // subpixel rows
  int cols = 0;  // subpixel columns
  SampleLayout layout = SampleLayout::kFourTap;
  std::span<const float> samples;
  std::span<const std::uint16_t> codes = {};
  std::span<const std::int16_t> signed_codes = {};

  bool has_codes() const { return !codes.empty(); }
  bool has_signed_codes() const { return !signed_codes.empty(); }
  // Kinds of samples present (1 for a well-formed non-empty frame).
  int sample_kinds() const {
    return (samples.empty() ? 0 : 1) + (has_codes() ? 1 : 0) +
           (has_signed_codes() ? 1 : 0);
  }
  std::size_t sample_count() const {
    return has_codes()          ? codes.size()
           : has_signed_codes() ? signed_codes.size()
                                : samples.size();
  }
};

}  // namespace tof
