#include "tof/pixel_paths.h"

#include <algorithm>
#include <numeric>

namespace tof {

void SortPathsByDepth(PixelPaths* paths) {
  const int n = paths->count;
  std::array<int, kMaxPaths> order;
  std::iota(order.begin(), order.begin() + n, 0);
  std::sort(order.begin(), order.begin() + n, [&](int a, int b) {
    return paths->depth_m[a] < paths->depth_m[b];
  });
  PixelPaths sorted = *paths;
  for (int i = 0; i < n; ++i) {
    sorted.depth_m[i] = paths->depth_m[order[i]];
    sorted.amplitude[i] = paths->amplitude[order[i]];
  }
  *paths = sorted;
}

}  // namespace tof
