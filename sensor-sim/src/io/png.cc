#include "tof/io/png.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <memory>

namespace tof::io {
namespace {

// Polynomial fits of the colormaps (Turbo: A. Mikhailov / R. Du's
// approximation, max error < 1 %; viridis: M. Zucker's fit).
std::array<double, 3> Turbo(double x) {
  const double x2 = x * x, x3 = x2 * x, x4 = x2 * x2, x5 = x4 * x;
  const double r = 0.13572138 + 4.61539260 * x - 42.66032258 * x2 +
                   132.13108234 * x3 - 152.94239396 * x4 + 59.28637943 * x5;
  const double g = 0.09140261 + 2.19418839 * x + 4.84296658 * x2 -
                   14.18503333 * x3 + 4.27729857 * x4 + 2.82956604 * x5;
  const double b = 0.10667330 + 12.64194608 * x - 60.58204836 * x2 +
                   110.36276771 * x3 - 89.90310912 * x4 + 27.34824973 * x5;
  return {r, g, b};
}

std::array<double, 3> Viridis(double t) {
  static constexpr double c[7][3] = {
      {0.2777273272234177, 0.005407344544966578, 0.3340998053353061},
      {0.1050930431085774, 1.404613529898575, 1.384590162594685},
      {-0.3308618287255563, 0.214847559468213, 0.09509516302823659},
      {-4.634230498983486, -5.799100973351585, -19.33244095627987},
      {6.228269936347081, 14.17993336680509, 56.69055260068105},
      {4.776384997670288, -13.74514537774601, -65.35303263337234},
      {-5.435455855934631, 4.645852612178535, 26.3124352495832}};
  std::array<double, 3> out{};
  for (int ch = 0; ch < 3; ++ch) {
    double v = c[6][ch];
    for (int k = 5; k >= 0; --k) v = c[k][ch] + t * v;
    out[ch] = v;
  }
  return out;
}

std::uint8_t ToByte(double v) {
  return static_cast<std::uint8_t>(
      std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
}

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};

}  // namespace

const char* ColormapName(Colormap colormap) {
  switch (colormap) {
    case Colormap::kTurbo:
      return "turbo";
    case Colormap::kViridis:
      return "viridis";
    case Colormap::kGrey:
      return "grey";
  }
  return "unknown";
}

StatusOr<Colormap> ParseColormap(const std::string& name) {
  if (name == "turbo") return Colormap::kTurbo;
  if (name == "viridis") return Colormap::kViridis;
  if (name == "grey" || name == "gray") return Colormap::kGrey;
  return InvalidArgument("unknown colormap '" + name +
                         "' (known: turbo, viridis, grey)");
}

std::array<std::uint8_t, 3> ColormapRgb(Colormap colormap, double t) {
  if (!(t >= 0.0)) t = 0.0;  // also NaN
  if (t > 1.0) t = 1.0;
  std::array<double, 3> rgb{};
  switch (colormap) {
    case Colormap::kTurbo:
      rgb = Turbo(t);
      break;
    case Colormap::kViridis:
      rgb = Viridis(t);
      break;
    case Colormap::kGrey:
      rgb = {t, t, t};
      break;
  }
  return {ToByte(rgb[0]), ToByte(rgb[1]), ToByte(rgb[2])};
}

Status WritePng(const std::string& path, const PngImage& image) {
  if (image.width <= 0 || image.height <= 0) {
    return InvalidArgument("PNG size " + std::to_string(image.width) + "x" +
                           std::to_string(image.height) + " is not positive");
  }
  if (image.channels != 1 && image.channels != 3) {
    return InvalidArgument("PNG channels must be 1 or 3, got " +
                           std::to_string(image.channels));
  }
  const std::size_t expected =
      static_cast<std::size_t>(image.width) * image.height * image.channels;
  if (image.pixels.size() != expected) {
    return InvalidArgument("PNG pixel buffer has " +
                           std::to_string(image.pixels.size()) +
                           " bytes, expected " + std::to_string(expected));
  }
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "wb"));
  if (!file) return InvalidArgument("cannot create PNG file '" + path + "'");
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return Internal("png_create_write_struct failed");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return Internal("png_create_info_struct failed");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return InvalidArgument("libpng failed writing '" + path + "'");
  }
  png_init_io(png, file.get());
  png_set_IHDR(png,
               info,
               static_cast<png_uint_32>(image.width),
               static_cast<png_uint_32>(image.height),
               8,
               image.channels == 1 ? PNG_COLOR_TYPE_GRAY : PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  const std::size_t stride =
      static_cast<std::size_t>(image.width) * image.channels;
  for (int r = 0; r < image.height; ++r) {
    png_write_row(png, const_cast<png_bytep>(image.pixels.data() + r * stride));
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fflush(file.get()) != 0) {
    return InvalidArgument("cannot write PNG file '" + path + "'");
  }
  return Status::Ok();
}

StatusOr<PngImage> MapToImage(int rows,
                              int cols,
                              std::span<const float> values,
                              double min_value,
                              double max_value,
                              Colormap colormap) {
  if (rows <= 0 || cols <= 0) {
    return InvalidArgument("image size " + std::to_string(rows) + "x" +
                           std::to_string(cols) + " is not positive");
  }
  if (values.size() != static_cast<std::size_t>(rows) * cols) {
    return InvalidArgument(
        "image of " + std::to_string(rows) + "x" + std::to_string(cols) +
        " needs " + std::to_string(static_cast<std::size_t>(rows) * cols) +
        " values, got " + std::to_string(values.size()));
  }
  if (!std::isfinite(min_value) || !std::isfinite(max_value) ||
      !(max_value > min_value)) {
    return InvalidArgument("value range [" + std::to_string(min_value) + ", " +
                           std::to_string(max_value) +
                           "] must be finite with max > min");
  }
  PngImage image;
  image.width = cols;
  image.height = rows;
  image.channels = colormap == Colormap::kGrey ? 1 : 3;
  image.pixels.assign(values.size() * image.channels, 0);
  const double scale = 1.0 / (max_value - min_value);
  for (std::size_t i = 0; i < values.size(); ++i) {
    const float v = values[i];
    if (!std::isfinite(v)) continue;  // black
    const double t = (v - min_value) * scale;
    if (image.channels == 1) {
      image.pixels[i] = ToByte(t);
    } else {
      const auto rgb = ColormapRgb(colormap, t);
      std::copy(rgb.begin(), rgb.end(), image.pixels.begin() + 3 * i);
    }
  }
  return image;
}

Status WriteColormappedPng(const std::string& path,
                           int rows,
                           int cols,
                           std::span<const float> values,
                           double min_value,
                           double max_value,
                           Colormap colormap) {
  StatusOr<PngImage> image =
      MapToImage(rows, cols, values, min_value, max_value, colormap);
  if (!image.ok()) {
    return Status(image.status().code(),
                  "'" + path + "': " + image.status().message());
  }
  return WritePng(path, *image);
}

Status WriteGreyscalePng(const std::string& path,
                         int rows,
                         int cols,
                         std::span<const float> values,
                         double min_value,
                         double max_value) {
  return WriteColormappedPng(
      path, rows, cols, values, min_value, max_value, Colormap::kGrey);
}

StatusOr<PngImage> ReadPng(const std::string& path) {
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb"));
  if (!file) return InvalidArgument("cannot open PNG file '" + path + "'");
  unsigned char signature[8] = {};
  if (std::fread(signature, 1, 8, file.get()) != 8 ||
      png_sig_cmp(signature, 0, 8) != 0) {
    return InvalidArgument("'" + path + "' is not a PNG file");
  }
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return Internal("png_create_read_struct failed");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return Internal("png_create_info_struct failed");
  }
  PngImage image;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return InvalidArgument("libpng failed reading '" + path +
                           "' (corrupt or truncated)");
  }
  png_init_io(png, file.get());
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  png_set_strip_16(png);
  png_set_strip_alpha(png);
  png_set_palette_to_rgb(png);
  png_set_expand_gray_1_2_4_to_8(png);
  png_read_update_info(png, info);
  image.width = static_cast<int>(png_get_image_width(png, info));
  image.height = static_cast<int>(png_get_image_height(png, info));
  image.channels = static_cast<int>(png_get_channels(png, info));
  const std::size_t stride = png_get_rowbytes(png, info);
  image.pixels.resize(stride * image.height);
  for (int r = 0; r < image.height; ++r) {
    png_read_row(png, image.pixels.data() + r * stride, nullptr);
  }
  png_destroy_read_struct(&png, &info, nullptr);
  return image;
}

}  // namespace tof::io
