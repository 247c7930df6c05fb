#pragma once
// Latency summary of a load run: nearest-rank percentiles over every
// recorded sample. The p-th percentile (0 < p <= 100) of n sorted samples
// x_1 <= ... <= x_n is x_k with k = ceil(p / 100 * n): the smallest sample
// such that at least p % of the samples are <= it. p50 of {1, 2, 3, 4} is 2,
// p99 of 100 samples is the 99th, max is x_n.

#include <cstddef>
#include <vector>

#include "tof/status.h"

namespace tof::client {

struct LatencySummary {
  std::size_t count = 0;
  double mean_s = 0;
  double p50_s = 0;
  double p95_s = 0;
  double p99_s = 0;
  double max_s = 0;
};

// Nearest-rank percentile of `samples` (any order; copied and sorted).
// Errors: no samples, p outside (0, 100], a NaN sample.
StatusOr<double> Percentile(std::vector<double> samples, double p);

// All of LatencySummary at once (one sort). Zero count and zero fields for
// no samples.
LatencySummary Summarize(std::vector<double> samples);

}  // namespace tof::client
