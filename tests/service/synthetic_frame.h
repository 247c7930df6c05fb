#pragma once
// Synthetic raw frames built from known scene phasors, for service tests.
// For a macro-pixel with paths (a_k, d_k) every subpixel of harmonic l sees
//   X_l = sum_k a_k exp(-j l w0 t_k),  t_k = 2 d_k / c,
// and its taps are chosen so the four-bucket decode returns exactly X_l:
//   m(0) = B + Re X / 2, m(pi) = B - Re X / 2,
//   m(3pi/2) = B + Im X / 2, m(pi/2) = B - Im X / 2  (B: ambient offset).
// An optional per-harmonic gain g_l models the instrument response.

#include <cmath>
#include <complex>
#include <functional>
#include <vector>

#include "tof/mosaic_tile.h"
#include "tof/raw_frame.h"
#include "tof/units.h"

namespace tof::testing {

struct ScenePath {
  double depth_m;
  double amplitude;
};

// paths_at(macro_row, macro_col) gives the paths of that macro-pixel.
inline std::vector<float> SyntheticSamples(
    int rows,
    int cols,
    SampleLayout layout,
    const std::function<std::vector<ScenePath>(int, int)>& paths_at,
    const MosaicTile& tile = MosaicTile::Default(),
    double base_frequency_hz = kDefaultBaseFrequencyHz,
    double ambient = 100.0,
    const std::function<std::complex<double>(int)>& gain_of_harmonic = {}) {
  const int spp = SamplesPerSubpixel(layout);
  std::vector<float> samples(static_cast<std::size_t>(rows) * cols * spp);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int l = tile.harmonic_at(r % tile.height(), c % tile.width());
      std::complex<double> x = 0;
      for (const ScenePath& p : paths_at(r / tile.height(), c / tile.width())) {
        const double phase =
            kTwoPi * l * base_frequency_hz * DepthToDelay(p.depth_m);
        x += p.amplitude * std::polar(1.0, -phase);
      }
      if (gain_of_harmonic) x *= gain_of_harmonic(l);
      float* s = &samples[(static_cast<std::size_t>(r) * cols + c) * spp];
      if (layout == SampleLayout::kFourTap) {
        s[0] = static_cast<float>(ambient + x.real() / 2);
        s[1] = static_cast<float>(ambient - x.real() / 2);
        s[2] = static_cast<float>(ambient - x.imag() / 2);
        s[3] = static_cast<float>(ambient + x.imag() / 2);
      } else {
        s[0] = static_cast<float>(x.real());
        s[1] = static_cast<float>(-x.imag());
      }
    }
  }
  return samples;
}

}  // namespace tof::testing
