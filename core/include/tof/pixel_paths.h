#pragma once
// The result of depth retrieval for one macro-pixel: up to kMaxPaths optical
// paths, sorted by increasing depth (path 0 is the nearest).

#include <array>

namespace tof {

inline constexpr int kMaxPaths = 16;

struct PixelPaths {
  int count = 0;                            // paths found, 0..kMaxPaths
  std::array<double, kMaxPaths> depth_m{};  // [0, unambiguous range)
  // Magnitude of each path's complex amplitude, in the phasor's units.
  std::array<double, kMaxPaths> amplitude{};
  // Relative model residual ||X - V a|| / ||X|| of the fitted paths against
  // the coefficients they came from: 0 is a perfect fit, 1 explains nothing.
  double residual = 0.0;
};

// Sorts the first `count` paths by increasing depth (amplitudes follow).
void SortPathsByDepth(PixelPaths* paths);

}  // namespace tof
