#pragma once
// Random multipath scenes for estimator tests: depths at least a separation
// apart, real positive amplitudes, and their ideal coefficients
// X_l = sum_k a_k exp(-j w_l t_k) (phasor_cube.h convention).

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/units.h"

namespace tof::testing {

struct RandomPaths {
  std::vector<double> depth_m;    // sorted, increasing
  std::vector<double> amplitude;  // real, positive
};

inline PhasorVector Synthesize(const FrequencyPlan& plan,
                               const RandomPaths& scene) {
  PhasorVector x = PhasorVector::Zero(plan.size());
  for (std::size_t k = 0; k < scene.depth_m.size(); ++k) {
    const double t = DepthToDelay(scene.depth_m[k]);
    for (int l = 0; l < plan.size(); ++l) {
      x[l] +=
          scene.amplitude[k] * std::polar(1.0, -plan.angular_frequency(l) * t);
    }
  }
  return x;
}

// Depths in [1 m, range_m - 1 m), at least `separation_m` apart. Amplitudes
// 1, 1/4, 1/16 in random order when `fixed_amplitudes` (P <= 3), else
// uniform in [0.3, 1].
inline RandomPaths RandomScene(std::mt19937_64& rng,
                               int paths,
                               double range_m,
                               double separation_m,
                               bool fixed_amplitudes = false) {
  std::uniform_real_distribution<double> depth(1.0, range_m - 1.0);
  std::uniform_real_distribution<double> amplitude(0.3, 1.0);
  RandomPaths scene;
  while (static_cast<int>(scene.depth_m.size()) < paths) {
    const double d = depth(rng);
    bool ok = true;
    for (double e : scene.depth_m) ok = ok && std::abs(d - e) >= separation_m;
    if (ok) scene.depth_m.push_back(d);
  }
  std::sort(scene.depth_m.begin(), scene.depth_m.end());
  std::vector<double> fixed = {1.0, 0.25, 1.0 / 16};
  fixed_amplitudes = fixed_amplitudes && paths <= 3;
  if (fixed_amplitudes) std::shuffle(fixed.begin(), fixed.begin() + paths, rng);
  for (int k = 0; k < paths; ++k) {
    scene.amplitude.push_back(fixed_amplitudes ? fixed[k] : amplitude(rng));
  }
  return scene;
}

}  // namespace tof::testing
