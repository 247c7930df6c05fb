#pragma once
// IDFT with super-resolution factor lambda (paper eq. 13): the coefficients
// are back-projected onto a delay grid of lambda * N points over one
// unambiguous range, and the P strongest local maxima of |x_n| at least
// min_separation_m apart are the paths. Amplitude = |x_n| at the peak
// (the 1/N normalisation of eq. 13 makes a lone path's peak equal |a|).

#include "tof/estimator.h"

namespace tof {

struct IdftOptions {
  double lambda = 1000.0;         // super-resolution factor, >= 1
  double min_separation_m = 1.0;  // closest two reported peaks may be, m
  // Peaks below this fraction of the strongest are not reported as paths.
  double relative_peak_threshold = 0.02;
  // Evaluate |x_n| at every grid point (the straightforward eq. 13, the
  // reference the tests compare with). Default: a coarse pass, then the fine
  // grid only around the coarse local maxima; the same peaks.
  bool full_grid = false;
};

// Errors: lambda < 1 or non-finite, min_separation_m < 0.
StatusOr<std::unique_ptr<Estimator>> MakeIdftEstimator(
    const FrequencyPlan& plan, const IdftOptions& options = {});

}  // namespace tof
