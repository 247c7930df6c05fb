#include "tof/client/latency_stats.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

namespace tof::client {
namespace {

// Index (0-based) of the nearest-rank p-th percentile among n sorted samples.
std::size_t NearestRankIndex(std::size_t n, double p) {
  const double rank = std::ceil(p / 100.0 * static_cast<double>(n));
  const auto k = static_cast<std::size_t>(std::max(1.0, rank));
  return std::min(k, n) - 1;
}

}  // namespace

StatusOr<double> Percentile(std::vector<double> samples, double p) {
  if (samples.empty()) return InvalidArgument("percentile of no samples");
  if (!(p > 0.0 && p <= 100.0)) {
    return InvalidArgument("percentile p = " + std::to_string(p) +
                           " is outside (0, 100]");
  }
  for (double s : samples) {
    if (std::isnan(s)) return InvalidArgument("latency sample is NaN");
  }
  const std::size_t k = NearestRankIndex(samples.size(), p);
  std::nth_element(samples.begin(), samples.begin() + k, samples.end());
  return samples[k];
}

LatencySummary Summarize(std::vector<double> samples) {
  LatencySummary out;
  std::erase_if(samples, [](double s) { return std::isnan(s); });
  if (samples.empty()) return out;
  std::sort(samples.begin(), samples.end());
  const std::size_t n = samples.size();
  out.count = n;
  out.mean_s = std::accumulate(samples.begin(), samples.end(), 0.0) /
               static_cast<double>(n);
  out.p50_s = samples[NearestRankIndex(n, 50)];
  out.p95_s = samples[NearestRankIndex(n, 95)];
  out.p99_s = samples[NearestRankIndex(n, 99)];
  out.max_s = samples.back();
  return out;
}

}  // namespace tof::client
