#pragma once
// The ideal measurement model of crlb.h for Monte Carlo experiments:
// X_l = sum_k a_k exp(-j w_l t_k) + n_l, n_l circular complex white Gaussian
// with E|n_l|^2 = sigma^2 (SNR as defined in crlb.h: strongest path's
// per-coefficient power over sigma^2).

#include <cstdint>
#include <random>
#include <span>

#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"

namespace tof::accuracy {

// The experiments' random engine: fixed, portable algorithm (mt19937_64);
// normal variates come from our own Box-Muller so results do not depend on
// the standard library's distribution implementation.
class Rng final {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  double Uniform();                      // [0, 1)
  double Uniform(double lo, double hi);  // [lo, hi)
  double Gaussian();                     // N(0, 1)
  std::uint64_t Next() { return engine_(); }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// Noise-free coefficients of real-amplitude paths, plan order.
PhasorVector IdealCoefficients(const FrequencyPlan& plan,
                               std::span<const double> depths_m,
                               std::span<const double> amplitudes);

// Adds n_l with E|n_l|^2 = noise_variance to every coefficient.
void AddWhiteNoise(double noise_variance, Rng* rng, PhasorVector* x);

}  // namespace tof::accuracy
