#pragma once
// Depth-error bookkeeping for Monte Carlo experiments.
//
// Errors are wrapped: depth is only defined modulo the unambiguous range R,
// so an estimate of 37.46 m for a target at 0.01 m is 2 cm off, not 37 m.
// Estimated paths are matched to the true ones greedily in order of true
// amplitude: the strongest true path is judged by the estimate nearest to
// it, the next strongest by the nearest of those left, and so on (so a
// spurious sidelobe cannot take the strongest path's estimate away, and a
// path wrapped across 0 / R is still matched). A true path with no estimate
// left is "missed".

#include <span>
#include <vector>

#include "tof/pixel_paths.h"

namespace tof::accuracy {

// Signed wrapped error estimate - truth in [-R/2, R/2).
double WrappedDepthError(double estimate_m, double truth_m, double range_m);

// One signed error per true path (truth order); NaN where the estimator
// returned too few paths for that true path to get one.
// Without amplitudes, truth order is the priority order.
std::vector<double> MatchPaths(const PixelPaths& estimate,
                               std::span<const double> truth_m,
                               double range_m,
                               std::span<const double> truth_amplitudes = {});

// Running error statistics of one quantity (one path of one method).
class ErrorStats final {
 public:
  // NaN counts as a miss and is excluded from the error moments.
  void Add(double error_m);
  // Adds the Cramer-Rao bound (standard deviation, m) of one trial; the
  // reference for the trials is sqrt(mean of squared bounds).
  void AddBound(double crlb_m) {
    bound_sq_ += crlb_m * crlb_m;
    ++bounds_;
  }
  void Merge(const ErrorStats& other);

  int count() const { return count_; }
  int misses() const { return misses_; }
  double miss_fraction() const;
  double rmse() const;  // NaN with no samples
  double mae() const;
  double bias() const;
  double max_abs() const { return max_abs_; }
  double crlb() const;           // sqrt(mean squared bound), NaN if none
  double ratio_to_crlb() const;  // rmse() / crlb()
  // Fraction of the found samples with |error| <= limit.
  double FractionWithin(double limit_m) const;

 private:
  int count_ = 0;
  int misses_ = 0;
  double sum_ = 0.0;
  double sum_abs_ = 0.0;
  double sum_sq_ = 0.0;
  double max_abs_ = 0.0;
  double bound_sq_ = 0.0;
  int bounds_ = 0;
  std::vector<float> abs_errors_;
};

// Percentile-group MAE (paper Table V): the absolute errors sorted
// ascending; for each group [lo, hi) of percentiles (in %, e.g. 0-75) the
// mean of the errors ranked within it. Returns one value per group (NaN for
// an empty group).
std::vector<double> PercentileGroupMae(std::vector<double> abs_errors,
                                       std::span<const double> edges_percent);

}  // namespace tof::accuracy
