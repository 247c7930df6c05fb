#include "tof/accuracy/error_stats.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include "tof/pixel_paths.h"

namespace tof::accuracy {

double WrappedDepthError(double estimate_m, double truth_m, double range_m) {
  double e = std::fmod(estimate_m - truth_m, range_m);
  if (e < -0.5 * range_m) e += range_m;
  if (e >= 0.5 * range_m) e -= range_m;
  return e;
}

std::vector<double> MatchPaths(const PixelPaths& estimate,
                               std::span<const double> truth_m,
                               double range_m,
                               std::span<const double> truth_amplitudes) {
  const int p = static_cast<int>(truth_m.size());
  std::vector<double> errors(p, std::numeric_limits<double>::quiet_NaN());
  // Greedy: the strongest true path takes the estimate nearest to it, then
  // the next strongest from the estimates left, and so on.
  std::vector<int> order(p);
  std::iota(order.begin(), order.end(), 0);
  if (static_cast<int>(truth_amplitudes.size()) == p) {
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return truth_amplitudes[a] > truth_amplitudes[b];
    });
  }
  std::array<bool, kMaxPaths> used{};
  for (int k : order) {
    int arg = -1;
    double err = 0.0;
    for (int i = 0; i < estimate.count; ++i) {
      if (used[i]) continue;
      const double e =
          WrappedDepthError(estimate.depth_m[i], truth_m[k], range_m);
      if (arg < 0 || std::abs(e) < std::abs(err)) {
        arg = i;
        err = e;
      }
    }
    if (arg < 0) break;  // estimates exhausted: the rest are missed
    used[arg] = true;
    errors[k] = err;
  }
  return errors;
}

void ErrorStats::Add(double error_m) {
  if (std::isnan(error_m)) {
    ++misses_;
    return;
  }
  ++count_;
  sum_ += error_m;
  sum_abs_ += std::abs(error_m);
  sum_sq_ += error_m * error_m;
  max_abs_ = std::max(max_abs_, std::abs(error_m));
  abs_errors_.push_back(static_cast<float>(std::abs(error_m)));
}

void ErrorStats::Merge(const ErrorStats& other) {
  count_ += other.count_;
  misses_ += other.misses_;
  sum_ += other.sum_;
  sum_abs_ += other.sum_abs_;
  sum_sq_ += other.sum_sq_;
  max_abs_ = std::max(max_abs_, other.max_abs_);
  bound_sq_ += other.bound_sq_;
  bounds_ += other.bounds_;
  abs_errors_.insert(
      abs_errors_.end(), other.abs_errors_.begin(), other.abs_errors_.end());
}

double ErrorStats::miss_fraction() const {
  const int total = count_ + misses_;
  return total == 0 ? std::numeric_limits<double>::quiet_NaN()
                    : static_cast<double>(misses_) / total;
}

double ErrorStats::rmse() const {
  return count_ == 0 ? std::numeric_limits<double>::quiet_NaN()
                     : std::sqrt(sum_sq_ / count_);
}

double ErrorStats::mae() const {
  return count_ == 0 ? std::numeric_limits<double>::quiet_NaN()
                     : sum_abs_ / count_;
}

double ErrorStats::bias() const {
  return count_ == 0 ? std::numeric_limits<double>::quiet_NaN() : sum_ / count_;
}

double ErrorStats::crlb() const {
  return bounds_ == 0 ? std::numeric_limits<double>::quiet_NaN()
                      : std::sqrt(bound_sq_ / bounds_);
}

double ErrorStats::ratio_to_crlb() const { return rmse() / crlb(); }

double ErrorStats::FractionWithin(double limit_m) const {
  if (abs_errors_.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto within = std::count_if(abs_errors_.begin(),
                                    abs_errors_.end(),
                                    [&](float e) { return e <= limit_m; });
  return static_cast<double>(within) / abs_errors_.size();
}

std::vector<double> PercentileGroupMae(std::vector<double> abs_errors,
                                       std::span<const double> edges_percent) {
  std::sort(abs_errors.begin(), abs_errors.end());
  const std::size_t n = abs_errors.size();
  std::vector<double> out;
  for (std::size_t g = 0; g + 1 < edges_percent.size(); ++g) {
    const auto lo = static_cast<std::size_t>(
        std::floor(edges_percent[g] / 100.0 * static_cast<double>(n)));
    const auto hi = static_cast<std::size_t>(
        std::floor(edges_percent[g + 1] / 100.0 * static_cast<double>(n)));
    if (hi <= lo || hi > n) {
      out.push_back(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    out.push_back(
        std::accumulate(abs_errors.begin() + lo, abs_errors.begin() + hi, 0.0) /
        static_cast<double>(hi - lo));
  }
  return out;
}

}  // namespace tof::accuracy
