#pragma once
// Saving reconstructed (and ground-truth) depth maps for people and tools:
//   <dir>/<prefix>depth_m.npy     float32 [paths][rows][cols], NaN = no path
//   <dir>/<prefix>amplitude.npy   float32 [paths][rows][cols] (when given)
//   <dir>/<prefix>path<k>.png     path k (1-based) colour-mapped (Turbo) over
//                                 [min_depth_m, max_depth_m]; no path = black;
//                                 each macro-pixel drawn as png_scale x
//                                 png_scale image pixels (nearest neighbour)
// rows and cols are macro-pixels.

#include <span>
#include <string>
#include <vector>

#include "tof/client/path_rmse.h"
#include "tof/status.h"

namespace tof::client {

struct DepthRange {
  double min_m = 0;
  double max_m = 0;
};

// [0, 1.05 * largest finite depth] over all the views' planes; [0, 1] when
// none is finite.
DepthRange AutoDepthRange(std::span<const DepthPlanesView> views);

// Largest PNG magnification allowed.
inline constexpr int kMaxPngScale = 64;
// The magnification that makes the longer side at least 256 pixels
// (1 for images already that large), capped at kMaxPngScale.
int AutoPngScale(int rows, int cols);

// Writes the files above. `amplitude` may be empty (no amplitude.npy); else
// it has the depth planes' size; png_scale in [1, kMaxPngScale]. Errors name
// the file that failed.
Status WriteDepthOutputs(const std::string& dir,
                         const std::string& prefix,
                         const DepthPlanesView& depth,
                         std::span<const float> amplitude,
                         const DepthRange& range,
                         int png_scale,
                         std::vector<std::string>* written = nullptr);

}  // namespace tof::client
