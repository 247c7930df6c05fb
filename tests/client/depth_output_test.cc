#include "tof/client/depth_output.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "tof/io/npy.h"
#include "tof/io/png.h"

namespace tof::client {
namespace {

TEST(AutoPngScaleTest, SmallImagesAreMagnified) {
  EXPECT_EQ(AutoPngScale(32, 32), 8);
  EXPECT_EQ(AutoPngScale(32, 48), 6);
  EXPECT_EQ(AutoPngScale(300, 20), 1);
  EXPECT_EQ(AutoPngScale(1, 1), kMaxPngScale);
}

TEST(AutoDepthRangeTest, SpansZeroToBeyondTheFarthestPath) {
  const std::vector<float> depths = {1.0f, NAN, 8.0f, INFINITY};
  const DepthPlanesView view{1, 2, 2, depths};
  const DepthRange r =
      AutoDepthRange(std::span<const DepthPlanesView>(&view, 1));
  EXPECT_EQ(r.min_m, 0.0);
  EXPECT_NEAR(r.max_m, 8.4, 1e-6);
  const std::vector<float> none = {NAN};
  const DepthPlanesView empty{1, 1, 1, none};
  EXPECT_EQ(AutoDepthRange(std::span<const DepthPlanesView>(&empty, 1)).max_m,
            1.0);
}

TEST(WriteDepthOutputsTest, WritesNpyAndScaledPngPerPath) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("tof_depth_output_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  // 2 paths x 2 rows x 3 cols; path 2 absent except at (1, 2).
  const std::vector<float> depth = {
      1, 2, 3, 4, 5, 6, NAN, NAN, NAN, NAN, NAN, 9};
  const std::vector<float> amplitude(12, 0.5f);
  std::vector<std::string> written;
  ASSERT_TRUE(
      WriteDepthOutputs(
          dir, "x_", {2, 3, 2, depth}, amplitude, {0.0, 10.0}, 4, &written)
          .ok());
  EXPECT_EQ(written.size(), 4u);
  auto npy = io::ReadNpy(dir / "x_depth_m.npy");
  ASSERT_TRUE(npy.ok());
  EXPECT_EQ(npy->shape, (std::vector<std::int64_t>{2, 2, 3}));
  EXPECT_EQ(npy->view<float>()[11], 9.0f);
  auto png = io::ReadPng(dir / "x_path2.png");
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(png->width, 12);
  EXPECT_EQ(png->height, 8);
  // Absent paths are black; the one present pixel (1, 2) is coloured over
  // its whole 4 x 4 block.
  auto rgb = [&](int r, int c) {
    const std::size_t i = (static_cast<std::size_t>(r) * png->width + c) * 3;
    return png->pixels[i] + png->pixels[i + 1] + png->pixels[i + 2];
  };
  EXPECT_EQ(rgb(0, 0), 0);
  EXPECT_GT(rgb(4, 8), 0);
  EXPECT_GT(rgb(7, 11), 0);
  EXPECT_EQ(rgb(3, 11), 0);
  EXPECT_FALSE(
      WriteDepthOutputs(dir, "y_", {2, 3, 2, depth}, {}, {0.0, 10.0}, 0).ok());
  EXPECT_FALSE(
      WriteDepthOutputs(
          dir, "z_", {2, 3, 2, depth}, std::vector<float>(5), {0.0, 10.0}, 1)
          .ok());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace tof::client
