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
// Units are arbitrary (electrons, volts or ADC codes); the phasor inherits them.
//
// Samples come as float32, or as unsigned 16-bit ADC codes (what a capture
// gateway reads off a 12-bit sensor: half the bytes of float32, exact).
// Codes are four-tap only: differential samples are signed.

#include <cstddef>
#include <cstdint>
#include <span>

namespace tof {

enum class SampleLayout : std::uint8_t { kFourTap = 0, kDifferential = 1 };

constexpr int SamplesPerSubpixel(SampleLayout layout) {
  return layout == SampleLayout::kFourTap ? 4 : 2;
}

// A non-owning view of a raw frame. The caller keeps the samples alive.
// At most one of `samples` (float32) and `codes` (uint16 ADC codes) is
// non-empty; the one in use is indexed as described above.
struct RawFrameView {
  int rows = 0;  // subpixel rows
  int cols = 0;  // subpixel columns
  SampleLayout layout = SampleLayout::kFourTap;
  std::span<const float> samples;
  std::span<const std::uint16_t> codes = {};

  bool has_codes() const { return !codes.empty(); }
  std::size_t sample_count() const {
    return has_codes() ? codes.size() : samples.size();
  }
};

}  // namespace tof
