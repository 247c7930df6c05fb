#pragma once
// The simulated sensor's geometry and timing: a rows x cols array of 2-tap
// subpixels tiled by a MosaicTile (one tile = one macro-pixel), each subpixel
// demodulating harmonic l of f0, read in two subframes (taps A/B at 0/180
// degrees, then at 90/270 degrees), illuminated by a rectangular pulse of
// width pulse_width_s repeated at f0.
//
// Photometry (all in electrons, e-): a path of scene amplitude a delivers
//   a * signal_rate_e_per_s * exposure_s
// photo-electrons to each subframe of a subpixel, split between taps A and B
// by the correlation (see correlation_model.h). The pulse width does not
// change the mean signal (the average optical power is what is specified);
// it only low-pass filters the correlation (finite-pulse attenuation).

#include <cstdint>
#include <string>

#include "tof/frequency_plan.h"
#include "tof/mosaic_tile.h"
#include "tof/raw_frame.h"
#include "tof/status.h"

namespace tof::sim {

inline constexpr int kDefaultSensorRows = 128;
inline constexpr int kDefaultSensorCols = 128;
// Largest rows or cols accepted (the spec asks for at least 1024).
inline constexpr int kMaxSensorDimension = 8192;
inline constexpr double kDefaultExposureS = 50e-6;
inline constexpr double kDefaultPulseWidthS = 5e-9;  // 2 % duty at 4 MHz
// 20 000 e- per subframe for a = 1 in 50 us.
inline constexpr double kDefaultSignalRateEPerS = 4.0e8;

struct SensorConfig {
  int rows = kDefaultSensorRows;  // subpixel rows, multiple of tile.height()
  int cols = kDefaultSensorCols;  // subpixel cols, multiple of tile.width()
  FrequencyPlan plan = FrequencyPlan::Default();  // f0 = 4 MHz, l = 1..16
  MosaicTile tile = MosaicTile::Default();        // 4x4, l = 4r + c + 1
  double exposure_s = kDefaultExposureS;          // per subframe
  double pulse_width_s = kDefaultPulseWidthS;     // 0 = Dirac pulses
  SampleLayout layout = SampleLayout::kFourTap;   // output layout
  // Photo-electrons per second, per subframe, for a path of amplitude 1.
  double signal_rate_e_per_s = kDefaultSignalRateEPerS;

  int macro_rows() const { return rows / tile.height(); }
  int macro_cols() const { return cols / tile.width(); }
  double base_frequency_hz() const { return plan.base_frequency_hz(); }
  double period_s() const { return 1.0 / plan.base_frequency_hz(); }
  // pulse_width_s * f0 (0.02 for the defaults).
  double duty_cycle() const { return pulse_width_s * base_frequency_hz(); }
  // Photo-electrons per subframe for amplitude 1.
  double signal_electrons() const { return signal_rate_e_per_s * exposure_s; }
  int samples_per_subpixel() const { return SamplesPerSubpixel(layout); }

  // INVALID_ARGUMENT naming the field when: rows/cols not in
  // [1, kMaxSensorDimension] or not multiples of the tile size ("rows 130 is
  // not a multiple of the tile height 4"), the tile does not cover the plan,
  // exposure or signal rate not positive and finite, pulse width negative,
  // non-finite or not shorter than the period.
  Status Validate() const;
};

// "four-tap" / "differential" (the CLI spellings), and back.
const char* LayoutName(SampleLayout layout);
StatusOr<SampleLayout> ParseLayout(const std::string& name);

}  // namespace tof::sim
