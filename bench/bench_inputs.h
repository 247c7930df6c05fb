#pragma once
// Pre-generated, reproducible inputs for the benchmarks: noisy multipath
// phasors and raw four-tap frames, built from the measurement model
// X_l = sum_k a_k exp(-j w_l t_k) + noise (no simulator dependency, so the
// figures measure the core alone).

#include <cmath>
#include <random>
#include <vector>

#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/raw_frame.h"
#include "tof/units.h"

namespace tof::bench {

// Relative complex noise per coefficient (2 % of a unit path).
inline constexpr double kNoiseSigma = 0.02;

// `pixels` columns of P-path coefficients: depths uniform in
// [1 m, range - 1 m) at least 3 m apart, amplitudes in [0.3, 1], complex
// Gaussian noise of kNoiseSigma. Fixed seed.
inline PhasorMatrix NoisyPhasors(const FrequencyPlan& plan,
                                 int paths,
                                 int pixels,
                                 unsigned seed = 1234) {
  std::mt19937_64 rng(seed);
  const double range = plan.unambiguous_range_m();
  std::uniform_real_distribution<double> depth(1.0, range - 1.0);
  std::uniform_real_distribution<double> amplitude(0.3, 1.0);
  std::normal_distribution<double> noise(0.0, kNoiseSigma / std::sqrt(2.0));
  PhasorMatrix x = PhasorMatrix::Zero(plan.size(), pixels);
  for (int p = 0; p < pixels; ++p) {
    std::vector<double> depths;
    while (static_cast<int>(depths.size()) < paths) {
      const double d = depth(rng);
      bool ok = true;
      for (double e : depths) ok = ok && std::abs(d - e) >= 3.0;
      if (ok) depths.push_back(d);
    }
    for (double d : depths) {
      const double a = amplitude(rng);
      for (int l = 0; l < plan.size(); ++l) {
        x(l, p) +=
            a * std::polar(1.0, -plan.angular_frequency(l) * DepthToDelay(d));
      }
    }
    for (int l = 0; l < plan.size(); ++l) {
      x(l, p) += Complex(noise(rng), noise(rng));
    }
  }
  return x;
}

// A raw four-tap frame of rows x cols subpixels with the default 4x4 tile
// (l = 4 r + c + 1) whose decode is the given macro-pixel phasors
// (mrows x mcols macro-pixels, column-major cube order as PhasorCube):
// m(0) = B + Re/2, m(pi) = B - Re/2, m(3pi/2) = B + Im/2, m(pi/2) = B - Im/2.
inline std::vector<float> RawFrameFromPhasors(const PhasorMatrix& x,
                                              int mrows,
                                              int mcols) {
  constexpr int kTile = 4;
  constexpr float kOffset = 100.0f;  // ambient + dark level, cancels out
  const int rows = mrows * kTile;
  const int cols = mcols * kTile;
  std::vector<float> samples(static_cast<std::size_t>(rows) * cols * 4);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int pixel = (r / kTile) * mcols + (c / kTile);
      const int l = (r % kTile) * kTile + (c % kTile);  // harmonic index - 1
      const Complex v = x(l, pixel);
      float* s = &samples[(static_cast<std::size_t>(r) * cols + c) * 4];
      s[0] = kOffset + static_cast<float>(v.real() / 2);  // m(0)
      s[1] = kOffset - static_cast<float>(v.real() / 2);  // m(pi)
      s[2] = kOffset - static_cast<float>(v.imag() / 2);  // m(pi/2)
      s[3] = kOffset + static_cast<float>(v.imag() / 2);  // m(3pi/2)
    }
  }
  return samples;
}

}  // namespace tof::bench
