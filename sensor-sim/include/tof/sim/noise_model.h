#pragma once
// Noise and sensor non-idealities, applied per tap in this order:
//   1. expected electrons: photo-electrons (scene, correlation) + ambient
//      light (ambient_rate_e_per_s * exposure, split evenly over the taps)
//      + dark signal (dark_rate_e_per_s * exposure, per tap)
//   2. fixed-pattern noise (per sensor, frame-independent, drawn from
//      fpn_seed): per-tap gain g = 1 + prnu_sigma * N(0,1) on photo and
//      ambient electrons, per-tap offset dsnu_sigma_electrons * N(0,1)
//   3. photon shot noise: Poisson(expected) (exact below 64 e-, the normal
//      approximation N(mu, mu) above, which matches mean and variance)
//   4. full-well saturation: clip to [0, full_well_electrons]
//   5. read noise: + read_noise_electrons * N(0,1) per read sample
//      (four-tap output: where all four taps of a subpixel are >= 64 e- and
//      6 sigma below full well, steps 3-5 are drawn as one Gaussian of
//      variance mu + read^2 - the same distribution except for the rounding
//      to whole electrons, a 1/12 e-^2 difference)
//   6. output: electrons as is (OutputUnits::kElectrons), or ADC codes
//      round(e / adc_gain_e_per_code) clipped to [0, 2^adc_bits - 1]
//      (kAdcCodes). adc_gain_e_per_code = 0 means full_well / (2^bits - 1),
//      so full well maps to the top code.
// Differential layout: the column outputs A - B of the taps after step 4;
// read noise is then added once per differential sample with
// sqrt(2) * read_noise_electrons, and the ADC is signed:
// round(d / gain) clipped to [-2^(bits-1), 2^(bits-1) - 1].
//
// Target-SNR mode (target_snr_db finite): shot and read noise are replaced by
// white Gaussian noise of standard deviation sigma on every output sample,
// with sigma set per macro-pixel so that
//   SNR_dB = 10 log10( mean_l |X_l|^2 / E|X_l - X_l,clean|^2 )
// equals target_snr_db, where the mean runs over the macro-pixel's subpixels
// and X_l is the four-bucket phasor of the clean (noise-free) samples in
// output units. For kFourTap, E|noise on X_l|^2 = 4 sigma^2; for
// kDifferential it is 2 sigma^2. Steps 1, 2, 4 and 6 still apply as
// configured; use NoiseConfig::TargetSnr() for a pure white-noise sensor
// (the model of the paper's Fig. 13).
//
// Randomness: a counter-based stream per (seed, frame index, subpixel row),
// so a frame is identical whatever the thread count and frame k can be made
// without making frames 0..k-1.

#include <cstdint>
#include <limits>

#include "tof/status.h"

namespace tof::sim {

enum class OutputUnits : std::uint8_t { kElectrons, kAdcCodes };

struct NoiseConfig {
  bool shot_noise = true;
  double read_noise_electrons = 5.0;       // rms per read sample
  double ambient_rate_e_per_s = 4.0e7;     // 2000 e- per subframe (both taps)
  double dark_rate_e_per_s = 2.0e6;        // 100 e- per tap per subframe
  double full_well_electrons = 100'000.0;  // per tap; <= 0 disables clipping
  double prnu_sigma = 0.01;                // relative gain FPN (1 %)
  double dsnu_sigma_electrons = 10.0;      // offset FPN, e-
  OutputUnits output_units = OutputUnits::kAdcCodes;
  int adc_bits = 12;                 // 1..24 for kAdcCodes
  double adc_gain_e_per_code = 0.0;  // 0 = full well / (2^bits - 1)
  double target_snr_db = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t seed = 1;      // temporal noise
  std::uint64_t fpn_seed = 7;  // fixed pattern (a property of the sensor)

  // Everything off: no noise, no offsets, no FPN, no clipping, output in
  // electrons. A frame is then exactly the expected photo-electrons.
  static NoiseConfig Ideal();
  // Ideal() plus white Gaussian noise at the given per-coefficient SNR.
  static NoiseConfig TargetSnr(double snr_db, std::uint64_t seed = 1);

  bool target_snr_mode() const { return target_snr_db == target_snr_db; }
  // Effective ADC gain (e- per code) for kAdcCodes.
  double EffectiveAdcGain() const;

  // INVALID_ARGUMENT naming the field: negative or non-finite rates, sigmas
  // or full well, adc_bits outside [1, 24] with kAdcCodes, adc gain negative,
  // kAdcCodes with gain 0 and no full well, target SNR = +-Inf.
  Status Validate() const;
};

}  // namespace tof::sim
