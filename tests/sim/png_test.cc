#include "tof/io/png.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace tof::io {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("tof_png_test_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(PngTest, GreyscaleRoundTripAndNanIsBlack) {
  const std::vector<float> values = {0.0f, 5.0f, 10.0f, NAN, 20.0f, -3.0f};
  ASSERT_TRUE(
      WriteGreyscalePng(TempPath("g.png"), 2, 3, values, 0.0, 10.0).ok());
  auto image = ReadPng(TempPath("g.png"));
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  EXPECT_EQ(image->width, 3);
  EXPECT_EQ(image->height, 2);
  EXPECT_EQ(image->channels, 1);
  EXPECT_EQ(image->pixels, (std::vector<std::uint8_t>{0, 128, 255, 0, 255, 0}));
}

TEST(PngTest, ColormappedDepthIsRgbWithBlackNan) {
  const std::vector<float> values = {0.0f, 0.5f, 1.0f, NAN};
  ASSERT_TRUE(WriteColormappedPng(
                  TempPath("c.png"), 2, 2, values, 0.0, 1.0, Colormap::kTurbo)
                  .ok());
  auto image = ReadPng(TempPath("c.png"));
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(image->channels, 3);
  const auto px = [&](int i) {
    return std::array<int, 3>{image->pixels[3 * i],
                              image->pixels[3 * i + 1],
                              image->pixels[3 * i + 2]};
  };
  EXPECT_EQ(px(3), (std::array<int, 3>{0, 0, 0}));
  // Turbo: dark blue/purple at 0, green-yellow in the middle, dark red at 1.
  EXPECT_LT(px(0)[0] + px(0)[1] + px(0)[2], 150);  // dark at the minimum
  EXPECT_GT(px(1)[1], 200);
  EXPECT_GT(px(2)[0], px(2)[2]);
  EXPECT_EQ(ColormapRgb(Colormap::kTurbo, 0.0),
            (std::array<std::uint8_t, 3>{35, 23, 27}));
}

TEST(PngTest, ViridisEndpoints) {
  // viridis(0) = #440154, viridis(1) = #fde725 (within the fit's error).
  const auto lo = ColormapRgb(Colormap::kViridis, 0.0);
  const auto hi = ColormapRgb(Colormap::kViridis, 1.0);
  EXPECT_NEAR(lo[0], 0x44, 3);
  EXPECT_NEAR(lo[1], 0x01, 3);
  EXPECT_NEAR(lo[2], 0x54, 3);
  EXPECT_NEAR(hi[0], 0xfd, 4);
  EXPECT_NEAR(hi[1], 0xe7, 4);
  EXPECT_NEAR(hi[2], 0x25, 6);
}

TEST(PngTest, ErrorsNameTheProblem) {
  const std::vector<float> values(6, 1.0f);
  Status s = WriteGreyscalePng(TempPath("e.png"), 2, 2, values, 0, 1);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("needs 4 values, got 6"), std::string::npos)
      << s.message();
  s = WriteGreyscalePng(TempPath("e.png"), 2, 3, values, 1, 1);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("max > min"), std::string::npos);
  s = WriteGreyscalePng("/nonexistent-dir/e.png", 2, 3, values, 0, 1);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("/nonexistent-dir/e.png"), std::string::npos);
  EXPECT_FALSE(ReadPng(TempPath("missing.png")).ok());
  EXPECT_FALSE(ParseColormap("jet").ok());
  EXPECT_EQ(*ParseColormap("gray"), Colormap::kGrey);
}

}  // namespace
}  // namespace tof::io
