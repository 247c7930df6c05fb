#pragma once
// Writing (and, for tests and tools, reading back) 8-bit PNG images through
// libpng: greyscale, RGB, and colour-mapped scalar images such as depth maps.
//
// Scalar images are row-major rows x cols float32 (the project's depth-map
// planes, see tof/depth_maps.h). A value v maps to t = (v - min) / (max - min)
// clamped to [0, 1]; NaN and +-Inf map to black.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tof/status.h"

namespace tof::io {

enum class Colormap : std::uint8_t {
  kTurbo,    // Google's Turbo (perceptual rainbow), the default for depth
  kViridis,  // matplotlib's viridis
  kGrey,     // black (min) to white (max)
};

// "turbo", "viridis", "grey".
const char* ColormapName(Colormap colormap);
// Accepts "turbo", "viridis", "grey"/"gray"; errors name the unknown value.
StatusOr<Colormap> ParseColormap(const std::string& name);

// RGB of t in [0, 1] (clamped) under the colormap.
std::array<std::uint8_t, 3> ColormapRgb(Colormap colormap, double t);

// An 8-bit image in memory: channels = 1 (grey) or 3 (RGB), row-major,
// pixels[(r * width + c) * channels + ch].
struct PngImage {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<std::uint8_t> pixels;
};

// Writes an 8-bit greyscale (channels 1) or RGB (channels 3) image. Errors:
// non-positive size, wrong pixel count, unsupported channel count, the file
// cannot be written (message names the path).
Status WritePng(const std::string& path, const PngImage& image);

// Colour-maps `values` (rows x cols) over [min_value, max_value] and writes
// an RGB PNG; NaN/Inf pixels are black. Errors: size mismatch, min >= max or
// non-finite range, write failure.
Status WriteColormappedPng(const std::string& path,
                           int rows,
                           int cols,
                           std::span<const float> values,
                           double min_value,
                           double max_value,
                           Colormap colormap = Colormap::kTurbo);

// Same as a greyscale (1-channel) PNG: black at min_value, white at max_value,
// NaN/Inf black.
Status WriteGreyscalePng(const std::string& path,
                         int rows,
                         int cols,
                         std::span<const float> values,
                         double min_value,
                         double max_value);

// Builds the image WriteColormappedPng / WriteGreyscalePng would write
// (kGrey gives channels 1, the others channels 3). Same errors.
StatusOr<PngImage> MapToImage(int rows,
                              int cols,
                              std::span<const float> values,
                              double min_value,
                              double max_value,
                              Colormap colormap);

// Reads an 8-bit grey or RGB PNG (other formats are converted to 8-bit grey
// or RGB by libpng: palette -> RGB, alpha dropped, 16-bit stripped).
// Errors name the path and what failed (not a PNG, truncated).
StatusOr<PngImage> ReadPng(const std::string& path);

}  // namespace tof::io
