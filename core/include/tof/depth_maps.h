#pragma once
// Per-path depth maps of one frame: the pipeline's output.
// Layout of the per-path planes: [path][row][col], row-major, float32.
// Paths are sorted by increasing depth per pixel; a pixel with fewer paths
// than max_paths has depth NaN and amplitude 0 in the unused planes.

#include <cstdint>
#include <vector>

namespace tof {

struct DepthMaps {
  int rows = 0;                          // macro-pixel rows
  int cols = 0;                          // macro-pixel columns
  int max_paths = 0;                     // number of planes
  std::vector<float> depth_m;            // max_paths * rows * cols
  std::vector<float> amplitude;          // max_paths * rows * cols
  std::vector<std::uint8_t> path_count;  // rows * cols
  std::vector<float> residual;           // rows * cols, see PixelPaths

  void Resize(int rows, int cols, int max_paths);
  std::size_t plane_size() const {
    return static_cast<std::size_t>(rows) * cols;
  }
  float& depth(int path, int r, int c) {
    return depth_m[path * plane_size() + static_cast<std::size_t>(r) * cols +
                   c];
  }
  float depth(int path, int r, int c) const {
    return depth_m[path * plane_size() + static_cast<std::size_t>(r) * cols +
                   c];
  }
};

}  // namespace tof
