#include "tof/depth_maps.h"

#include <limits>

namespace tof {

void DepthMaps::Resize(int new_rows, int new_cols, int new_max_paths) {
  rows = new_rows;
  cols = new_cols;
  max_paths = new_max_paths;
  const std::size_t plane = plane_size();
  depth_m.assign(plane * max_paths, std::numeric_limits<float>::quiet_NaN());
  amplitude.assign(plane * max_paths, 0.0f);
  path_count.assign(plane, 0);
  residual.assign(plane, 0.0f);
}

}  // namespace tof
