#include "tof/path_count.h"

#include <algorithm>

namespace tof {

int EstimatePathCount(std::span<const double> singular_values_descending,
                      int max_paths,
                      double threshold) {
  if (singular_values_descending.empty() || max_paths < 1) return 0;
  const double s1 = singular_values_descending[0];
  if (!(s1 > 0)) return 0;
  int count = 0;
  for (double s : singular_values_descending) {
    if (s > threshold * s1) ++count;
  }
  return std::clamp(count, 1, max_paths);
}

}  // namespace tof
