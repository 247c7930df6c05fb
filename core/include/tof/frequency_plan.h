#pragma once
// The frequency plan: which modulation frequencies f_l = l * f0 a sensor
// measures. Harmonic indices l are positive integers, strictly increasing.
// Default: f0 = 4 MHz, l = 1..16.

#include <vector>

#include "tof/status.h"

namespace tof {

class FrequencyPlan final {
 public:
  // f0 = 4 MHz, l = 1..16.
  static FrequencyPlan Default();
  // f0 = 4 MHz, l = 1..count.
  static StatusOr<FrequencyPlan> FirstHarmonics(
      int count, double base_frequency_hz = 4.0e6);
  // Any subset: base frequency > 0 and finite; harmonics >= 1, strictly
  // increasing, at least one. Errors name the offending entry.
  static StatusOr<FrequencyPlan> Create(double base_frequency_hz,
                                        std::vector<int> harmonics);

  double base_frequency_hz() const { return base_frequency_hz_; }
  const std::vector<int>& harmonics() const { return harmonics_; }
  int size() const { return static_cast<int>(harmonics_.size()); }
  int harmonic(int i) const { return harmonics_[i]; }
  double frequency_hz(int i) const {
    return harmonics_[i] * base_frequency_hz_;
  }
  // Angular frequency w_l = 2 pi l f0 of entry i, rad/s.
  double angular_frequency(int i) const;
  // Index of harmonic l in the plan, or -1.
  int IndexOf(int harmonic) const;
  // True when the harmonics form an arithmetic progression l0 + k s
  // (required by the matrix pencil, which needs uniform frequency sampling).
  bool IsUniform() const;
  // Spacing s of a uniform plan (1 for l = 1..N); 0 if not uniform.
  int HarmonicStep() const;
  // Depth range without ambiguity for the plan, c / (2 g f0) with g the
  // gcd of the harmonics (every phase l w0 t repeats when t grows by
  // 1 / (g f0)). 37.47 m for the default. For a uniform plan l0 + k s this
  // can exceed c / (2 s f0): odd harmonics (s = 2, g = 1) keep the full
  // c / (2 f0), though the matrix pencil, which sees only the shift
  // invariance of step s, identifies depths modulo c / (2 s f0).
  double unambiguous_range_m() const;

  bool operator==(const FrequencyPlan&) const = default;

 private:
  FrequencyPlan(double f0, std::vector<int> harmonics)
      : base_frequency_hz_(f0), harmonics_(std::move(harmonics)) {}
  double base_frequency_hz_;
  std::vector<int> harmonics_;
};

}  // namespace tof
