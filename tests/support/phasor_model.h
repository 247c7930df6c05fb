#pragma once
// Test support: the ideal multipath measurement model
// X_l = sum_k a_k exp(-j w_l t_k) (+ complex white Gaussian noise), and an
// assertion that prints both vectors when they differ.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>
#include <vector>

#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/units.h"

namespace tof::testing {

struct Path {
  double depth_m;
  double amplitude;
};

inline PhasorVector IdealPhasors(const FrequencyPlan& plan,
                                 const std::vector<Path>& paths) {
  PhasorVector x = PhasorVector::Zero(plan.size());
  for (int l = 0; l < plan.size(); ++l) {
    for (const Path& p : paths) {
      x[l] +=
          p.amplitude *
          std::polar(1.0, -plan.angular_frequency(l) * DepthToDelay(p.depth_m));
    }
  }
  return x;
}

// Adds complex white noise with E|n_l|^2 = sigma^2.
inline void AddNoise(double sigma, std::mt19937_64& rng, PhasorVector* x) {
  std::normal_distribution<double> gauss(0.0, sigma / std::sqrt(2.0));
  for (Eigen::Index l = 0; l < x->size(); ++l) {
    (*x)[l] += Complex(gauss(rng), gauss(rng));
  }
}

// Circular depth error within the unambiguous range.
inline double DepthError(double estimate_m, double truth_m, double range_m) {
  double d = std::fmod(std::abs(estimate_m - truth_m), range_m);
  return std::min(d, range_m - d);
}

inline ::testing::AssertionResult VectorsNear(const PhasorVector& a,
                                              const PhasorVector& b,
                                              double tolerance) {
  if (a.size() != b.size()) {
    return ::testing::AssertionFailure()
           << "sizes differ: " << a.size() << " vs " << b.size();
  }
  const double diff = (a - b).cwiseAbs().maxCoeff();
  if (diff <= tolerance) return ::testing::AssertionSuccess();
  std::ostringstream os;
  os << "max |a - b| = " << diff << " > " << tolerance
     << "\n a = " << a.transpose() << "\n b = " << b.transpose();
  return ::testing::AssertionFailure() << os.str();
}

}  // namespace tof::testing
