#include "tof/client/path_rmse.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace tof::client {
namespace {

constexpr float kNoPath = std::numeric_limits<float>::quiet_NaN();
constexpr double kRange = 37.4740572;  // c / (2 * 4 MHz)

TEST(WrappedDepthErrorTest, WrapsAcrossTheUnambiguousRange) {
  EXPECT_NEAR(WrappedDepthError(5.1, 5.0, kRange), 0.1, 1e-12);
  EXPECT_NEAR(WrappedDepthError(4.9, 5.0, kRange), -0.1, 1e-12);
  // 37.4 m estimated for 0.05 m: phase-wise 0.124 m short of the truth.
  EXPECT_NEAR(
      WrappedDepthError(37.4, 0.05, kRange), 37.4 - 0.05 - kRange, 1e-9);
  EXPECT_NEAR(WrappedDepthError(37.4, 0.05, 0.0), 37.35, 1e-12);
}

TEST(MatchPathsTest, EqualCountsMatchByRank) {
  const std::vector<double> truth = {1.0, 4.0, 9.0};
  const std::vector<double> estimate = {1.1, 3.8, 9.3};
  EXPECT_EQ(MatchPaths(truth, estimate, kRange), (std::vector<int>{0, 1, 2}));
}

TEST(MatchPathsTest, MissingEstimateGoesToTheNearestTruth) {
  const std::vector<double> truth = {1.0, 10.0};
  // One estimate near the far path: the near path is missing.
  EXPECT_EQ(MatchPaths(truth, std::vector<double>{9.9}, kRange),
            (std::vector<int>{-1, 0}));
  EXPECT_EQ(MatchPaths(truth, std::vector<double>{1.05}, kRange),
            (std::vector<int>{0, -1}));
  EXPECT_EQ(MatchPaths(truth, std::vector<double>{}, kRange),
            (std::vector<int>{-1, -1}));
}

TEST(MatchPathsTest, ExtraEstimatesAreLeftUnmatched) {
  const std::vector<double> truth = {6.0};
  const std::vector<double> estimate = {0.7, 6.02, 20.0};
  EXPECT_EQ(MatchPaths(truth, estimate, kRange), (std::vector<int>{1}));
}

TEST(MatchPathsTest, MatchingIsOrderPreserving) {
  // Both truths are nearest to estimate 1 but each needs its own.
  const std::vector<double> truth = {5.0, 5.2};
  const std::vector<double> estimate = {2.0, 5.1, 12.0};
  EXPECT_EQ(MatchPaths(truth, estimate, kRange), (std::vector<int>{0, 1}));
}

// Builds [paths][rows][cols] planes from per-pixel lists (NaN padded).
std::vector<float> Planes(int paths,
                          const std::vector<std::vector<float>>& pixels) {
  const std::size_t plane = pixels.size();
  std::vector<float> out(paths * plane, kNoPath);
  for (std::size_t p = 0; p < plane; ++p) {
    for (std::size_t k = 0; k < pixels[p].size(); ++k) {
      out[k * plane + p] = pixels[p][k];
    }
  }
  return out;
}

TEST(PathRmseAccumulatorTest, PerPathRmseMissingAndSpurious) {
  // 1 x 3 pixels. Truth: {1, 5}, {5}, {2, 8}.
  const std::vector<float> truth = Planes(2, {{1, 5}, {5}, {2, 8}});
  // Estimate: {1.1, 5.3}, {4.8, 30} (spurious 30), {8.2} (path 1 missing).
  const std::vector<float> estimate =
      Planes(2, {{1.1f, 5.3f}, {4.8f, 30.0f}, {8.2f}});
  PathRmseAccumulator acc(kRange);
  ASSERT_TRUE(acc.Add({1, 3, 2, truth}, {1, 3, 2, estimate}).ok());
  const RmseReport r = acc.Report();
  ASSERT_EQ(r.paths.size(), 2u);
  // Path 1 (nearest truth): pixels 0 (err 0.1) and 1 (err -0.2); pixel 2's
  // nearest path is missing.
  EXPECT_EQ(r.paths[0].pixels, 2u);
  EXPECT_EQ(r.paths[0].missing, 1u);
  EXPECT_NEAR(r.paths[0].rmse_m, std::sqrt((0.01 + 0.04) / 2), 1e-6);
  EXPECT_NEAR(r.paths[0].max_abs_error_m, 0.2, 1e-6);
  // Path 2: pixel 0 (err 0.3) and pixel 2 (err 0.2).
  EXPECT_EQ(r.paths[1].pixels, 2u);
  EXPECT_EQ(r.paths[1].missing, 0u);
  EXPECT_NEAR(r.paths[1].rmse_m, std::sqrt((0.09 + 0.04) / 2), 1e-6);
  EXPECT_EQ(r.spurious, 1u);
  EXPECT_EQ(r.frames, 1u);
}

TEST(PathRmseAccumulatorTest, AccumulatesOverFrames) {
  const std::vector<float> truth = Planes(1, {{3}});
  PathRmseAccumulator acc(kRange);
  ASSERT_TRUE(acc.Add({1, 1, 1, truth}, {1, 1, 1, Planes(1, {{3.3f}})}).ok());
  ASSERT_TRUE(acc.Add({1, 1, 1, truth}, {1, 1, 1, Planes(1, {{2.6f}})}).ok());
  const RmseReport r = acc.Report();
  EXPECT_EQ(r.frames, 2u);
  EXPECT_EQ(r.paths[0].pixels, 2u);
  EXPECT_NEAR(r.paths[0].rmse_m, std::sqrt((0.09 + 0.16) / 2), 1e-6);
}

TEST(PathRmseAccumulatorTest, NoMatchedPixelGivesNan) {
  const std::vector<float> truth = Planes(1, {{3}});
  PathRmseAccumulator acc(kRange);
  ASSERT_TRUE(acc.Add({1, 1, 1, truth}, {1, 1, 1, Planes(1, {{}})}).ok());
  const RmseReport r = acc.Report();
  EXPECT_TRUE(std::isnan(r.paths[0].rmse_m));
  EXPECT_EQ(r.paths[0].missing, 1u);
  EXPECT_NE(FormatRmseLines(r).find("rmse path=1 m=nan pixels=0 missing=1"),
            std::string::npos);
}

TEST(PathRmseAccumulatorTest, RejectsMismatchedShapes) {
  const std::vector<float> truth = Planes(1, {{3}, {4}});
  const std::vector<float> estimate = Planes(1, {{3}});
  PathRmseAccumulator acc(kRange);
  Status s = acc.Add({1, 2, 1, truth}, {1, 1, 1, estimate});
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("ground truth 1x2"), std::string::npos)
      << s.message();
  // A view whose size disagrees with its shape.
  s = acc.Add({1, 2, 2, truth}, {1, 2, 1, truth});
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("ground truth"), std::string::npos);
  EXPECT_EQ(acc.Report().frames, 0u);
}

TEST(FormatRmseLinesTest, MachineParseableLines) {
  RmseReport r;
  r.frames = 4;
  r.spurious = 7;
  r.paths.push_back({0, 1024, 3, 0.0123456, 0.05});
  const std::string text = FormatRmseLines(r);
  EXPECT_EQ(text,
            "rmse path=1 m=0.012346 pixels=1024 missing=3 max_abs_m=0.050000\n"
            "rmse spurious=7 frames=4\n");
}

}  // namespace
}  // namespace tof::client
