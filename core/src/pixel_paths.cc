#include "tof/pixel_paths.h"

#include <algorithm>
#include <numeric>

namespace tof {

void SortPathsByDepth(PixelPaths* paths) {
  // Insertion sort in place: counts are small (<= kMaxPaths, mostly 1..3).
  for (int i = 1; i < paths->count; ++i) {
    const double depth = paths->depth_m[i];
    const double amplitude = paths->amplitude[i];
    int j = i;
    for (; j > 0 && paths->depth_m[j - 1] > depth; --j) {
      paths->depth_m[j] = paths->depth_m[j - 1];
      paths->amplitude[j] = paths->amplitude[j - 1];
    }
    paths->depth_m[j] = depth;
    paths->amplitude[j] = amplitude;
  }
}

}  // namespace tof
