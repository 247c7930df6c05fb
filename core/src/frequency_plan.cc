#include "tof/frequency_plan.h"

#include <cmath>
#include <numeric>
#include <string>

#include "tof/units.h"

namespace tof {

FrequencyPlan FrequencyPlan::Default() {
  return *FirstHarmonics(16, kDefaultBaseFrequencyHz);
}

StatusOr<FrequencyPlan> FrequencyPlan::FirstHarmonics(
    int count, double base_frequency_hz) {
  if (count < 1) {
    return InvalidArgument("frequency plan: harmonic count " +
                           std::to_string(count) + " must be >= 1");
  }
  std::vector<int> harmonics(count);
  std::iota(harmonics.begin(), harmonics.end(), 1);
  return Create(base_frequency_hz, std::move(harmonics));
}

StatusOr<FrequencyPlan> FrequencyPlan::Create(double base_frequency_hz,
                                              std::vector<int> harmonics) {
  if (!std::isfinite(base_frequency_hz) || base_frequency_hz <= 0) {
    return InvalidArgument("frequency plan: base frequency " +
                           std::to_string(base_frequency_hz) +
                           " Hz must be finite and > 0");
  }
  if (harmonics.empty()) {
    return InvalidArgument("frequency plan: no harmonics");
  }
  for (std::size_t i = 0; i < harmonics.size(); ++i) {
    if (harmonics[i] < 1) {
      return InvalidArgument("frequency plan: harmonic[" + std::to_string(i) +
                             "] = " + std::to_string(harmonics[i]) +
                             " must be >= 1");
    }
    if (i > 0 && harmonics[i] <= harmonics[i - 1]) {
      return InvalidArgument(
          "frequency plan: harmonics must be strictly "
          "increasing, but harmonic[" +
          std::to_string(i) + "] = " + std::to_string(harmonics[i]) +
          " follows " + std::to_string(harmonics[i - 1]));
    }
  }
  return FrequencyPlan(base_frequency_hz, std::move(harmonics));
}

double FrequencyPlan::angular_frequency(int i) const {
  return kTwoPi * frequency_hz(i);
}

int FrequencyPlan::IndexOf(int harmonic) const {
  for (int i = 0; i < size(); ++i) {
    if (harmonics_[i] == harmonic) return i;
  }
  return -1;
}

bool FrequencyPlan::IsUniform() const { return HarmonicStep() > 0; }

int FrequencyPlan::HarmonicStep() const {
  if (size() == 1) return harmonics_[0];
  const int step = harmonics_[1] - harmonics_[0];
  for (int i = 2; i < size(); ++i) {
    if (harmonics_[i] - harmonics_[i - 1] != step) return 0;
  }
  return step;
}

double FrequencyPlan::unambiguous_range_m() const {
  int g = 0;
  for (int h : harmonics_) g = std::gcd(g, h);
  return UnambiguousRange(g * base_frequency_hz_);
}

}  // namespace tof
