#include "tof/accuracy/ideal_model.h"

#include <cmath>
#include <complex>

#include "tof/units.h"

namespace tof::accuracy {

double Rng::Uniform() {
  // 53 random bits -> [0, 1).
  return static_cast<double>(engine_() >> 11) * 0x1.0p-53;
}

double Rng::Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

double Rng::Gaussian() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u = 0.0;
  while (u == 0.0) u = Uniform();
  const double v = Uniform();
  const double radius = std::sqrt(-2.0 * std::log(u));
  spare_ = radius * std::sin(kTwoPi * v);
  has_spare_ = true;
  return radius * std::cos(kTwoPi * v);
}

PhasorVector IdealCoefficients(const FrequencyPlan& plan,
                               std::span<const double> depths_m,
                               std::span<const double> amplitudes) {
  PhasorVector x = PhasorVector::Zero(plan.size());
  for (std::size_t k = 0; k < depths_m.size(); ++k) {
    const double t = DepthToDelay(depths_m[k]);
    for (int l = 0; l < plan.size(); ++l) {
      x(l) += amplitudes[k] * std::polar(1.0, -plan.angular_frequency(l) * t);
    }
  }
  return x;
}

void AddWhiteNoise(double noise_variance, Rng* rng, PhasorVector* x) {
  const double s = std::sqrt(0.5 * noise_variance);
  for (Eigen::Index l = 0; l < x->size(); ++l) {
    const double re = rng->Gaussian();
    const double im = rng->Gaussian();
    (*x)(l) += Complex(s * re, s * im);
  }
}

}  // namespace tof::accuracy
