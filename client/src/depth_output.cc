#include "tof/client/depth_output.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "tof/io/npy.h"
#include "tof/io/png.h"

namespace tof::client {

DepthRange AutoDepthRange(std::span<const DepthPlanesView> views) {
  double max_depth = 0;
  for (const DepthPlanesView& view : views) {
    for (float d : view.depth_m) {
      if (std::isfinite(d)) max_depth = std::max(max_depth, double{d});
    }
  }
  if (max_depth <= 0) return {0.0, 1.0};
  return {0.0, 1.05 * max_depth};
}

int AutoPngScale(int rows, int cols) {
  constexpr int kMinPngSide = 256;
  const int side = std::max(1, std::max(rows, cols));
  return std::clamp((kMinPngSide + side - 1) / side, 1, kMaxPngScale);
}

Status WriteDepthOutputs(const std::string& dir,
                         const std::string& prefix,
                         const DepthPlanesView& depth,
                         std::span<const float> amplitude,
                         const DepthRange& range,
                         int png_scale,
                         std::vector<std::string>* written) {
  if (png_scale < 1 || png_scale > kMaxPngScale) {
    return InvalidArgument("PNG scale " + std::to_string(png_scale) +
                           " is not in [1, " + std::to_string(kMaxPngScale) +
                           "]");
  }
  TOF_RETURN_IF_ERROR(ValidateDepthPlanes(depth, prefix + "depth_m"));
  if (!amplitude.empty() && amplitude.size() != depth.depth_m.size()) {
    return InvalidArgument(
        prefix + "amplitude: " + std::to_string(amplitude.size()) +
        " values, depth has " + std::to_string(depth.depth_m.size()));
  }
  const std::vector<std::int64_t> shape = {depth.paths, depth.rows, depth.cols};
  const std::string base = dir + "/" + prefix;
  auto note = [&](const std::string& path) {
    if (written != nullptr) written->push_back(path);
  };
  TOF_RETURN_IF_ERROR(
      io::WriteNpyFloat32(base + "depth_m.npy", shape, depth.depth_m));
  note(base + "depth_m.npy");
  if (!amplitude.empty()) {
    TOF_RETURN_IF_ERROR(
        io::WriteNpyFloat32(base + "amplitude.npy", shape, amplitude));
    note(base + "amplitude.npy");
  }
  const std::size_t plane = static_cast<std::size_t>(depth.rows) * depth.cols;
  const int out_rows = depth.rows * png_scale;
  const int out_cols = depth.cols * png_scale;
  std::vector<float> scaled(static_cast<std::size_t>(out_rows) * out_cols);
  for (int k = 0; k < depth.paths; ++k) {
    const std::span<const float> src = depth.depth_m.subspan(k * plane, plane);
    for (int r = 0; r < out_rows; ++r) {
      for (int c = 0; c < out_cols; ++c) {
        scaled[static_cast<std::size_t>(r) * out_cols + c] =
            src[static_cast<std::size_t>(r / png_scale) * depth.cols +
                c / png_scale];
      }
    }
    const std::string path = base + "path" + std::to_string(k + 1) + ".png";
    TOF_RETURN_IF_ERROR(io::WriteColormappedPng(path,
                                                out_rows,
                                                out_cols,
                                                scaled,
                                                range.min_m,
                                                range.max_m,
                                                io::Colormap::kTurbo));
    note(path);
  }
  return Status::Ok();
}

}  // namespace tof::client
