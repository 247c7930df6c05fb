// Scenes and their ground truth: every built-in scene's truth is consistent
// with its frames (noise-free retrieval matches it), transient cubes load
// and render, bad input is named.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "sim/sim_test_util.h"
#include "tof/decode.h"
#include "tof/io/npy.h"
#include "tof/matrix_pencil.h"
#include "tof/units.h"

namespace tof::sim {
namespace {

using testing::MakeModel;
using testing::SmallConfig;

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("tof_scene_test_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

SceneOptions Options32() {
  SceneOptions o;
  o.macro_rows = 32;
  o.macro_cols = 32;
  return o;
}

// Renders `scene` noise-free on an ideal 128x128 sensor and decodes it.
PhasorCube RenderAndDecode(const Scene& scene, double* scale) {
  const SensorConfig config = SmallConfig(4 * scene.rows(), 4 * scene.cols());
  const SensorModel model = MakeModel(
      config, CorrelationModel::Ideal(config.plan), NoiseConfig::Ideal());
  auto frame = model.Render(scene, 0);
  EXPECT_TRUE(frame.ok()) << frame.status().ToString();
  auto cube = Decode(frame->view(), config.tile, config.plan);
  EXPECT_TRUE(cube.ok());
  *scale = model.ExpectedPhasorScale();
  return std::move(cube).value();
}

class BuiltinSceneTest : public ::testing::TestWithParam<std::string> {};

// Frames decode to the scene's ideal phasors, and for the reflective scenes
// the matrix pencil with the true path count recovers every true path.
TEST_P(BuiltinSceneTest, GroundTruthIsConsistentWithFrames) {
  auto scene = MakeBuiltinScene(GetParam(), Options32());
  ASSERT_TRUE(scene.ok()) << scene.status().ToString();
  const GroundTruth truth = scene->MakeGroundTruth();
  ASSERT_EQ(truth.rows, 32);
  ASSERT_EQ(truth.cols, 32);
  double scale = 0;
  const PhasorCube cube = RenderAndDecode(*scene, &scale);
  const FrequencyPlan plan = FrequencyPlan::Default();
  const PhasorMatrix ideal = scale * scene->IdealPhasors(plan).data;
  EXPECT_LT((cube.data - ideal).cwiseAbs().maxCoeff(),
            2e-6 * ideal.cwiseAbs().maxCoeff());

  auto estimator = MakeMatrixPencilEstimator(plan);
  ASSERT_TRUE(estimator.ok());
  double worst_depth = 0.0, worst_amp = 0.0;
  int pixels = 0;
  for (int r = 0; r < truth.rows; ++r) {
    for (int c = 0; c < truth.cols; ++c) {
      const std::size_t p = static_cast<std::size_t>(r) * truth.cols + c;
      const int count = truth.path_count[p];
      ASSERT_GE(count, 1);
      for (int k = 1; k < count; ++k) {  // sorted by depth
        ASSERT_LT(truth.depth_m[(k - 1) * truth.plane_size() + p],
                  truth.depth_m[k * truth.plane_size() + p]);
      }
      for (int k = count; k < truth.max_paths; ++k) {
        EXPECT_TRUE(std::isnan(truth.depth_m[k * truth.plane_size() + p]));
      }
      if (truth.has_diffuse) continue;  // checked in the corner test
      PixelPaths out;
      ASSERT_TRUE(
          (*estimator)->Estimate(cube.data.col(p) / scale, count, &out).ok());
      ASSERT_EQ(out.count, count);
      for (int k = 0; k < count; ++k) {
        worst_depth =
            std::max(worst_depth,
                     std::abs(out.depth_m[k] -
                              truth.depth_m[k * truth.plane_size() + p]));
        worst_amp =
            std::max(worst_amp,
                     std::abs(out.amplitude[k] -
                              truth.amplitude[k * truth.plane_size() + p]));
      }
      ++pixels;
    }
  }
  if (!truth.has_diffuse) {
    EXPECT_EQ(pixels, 32 * 32);
    EXPECT_LT(worst_depth, 1e-3) << GetParam();  // 1 mm, noise-free
    EXPECT_LT(worst_amp, 1e-3) << GetParam();
  }
}

INSTANTIATE_TEST_SUITE_P(All,
                         BuiltinSceneTest,
                         ::testing::ValuesIn(BuiltinSceneNames()),
                         [](const auto& info) {
                           std::string name = info.param;
                           for (char& ch : name) {
                             if (ch == '-') ch = '_';
                           }
                           return name;
                         });

TEST(SceneTest, BuiltinScenesHaveTheDocumentedShape) {
  const double range = UnambiguousRange(4e6);
  auto ramp = MakeBuiltinScene("ramp", Options32());
  ASSERT_TRUE(ramp.ok());
  const GroundTruth rt = ramp->MakeGroundTruth();
  EXPECT_NEAR(rt.depth_m[0], range * 0.5 / 32, 1e-4);
  EXPECT_NEAR(rt.depth_m[31], range * 31.5 / 32, 1e-4);

  auto two = MakeBuiltinScene("two-bounce", Options32());
  ASSERT_TRUE(two.ok());
  const GroundTruth tt = two->MakeGroundTruth();
  int two_path = 0;
  for (std::size_t p = 0; p < tt.plane_size(); ++p) {
    if (tt.path_count[p] == 2) {
      ++two_path;
      EXPECT_FLOAT_EQ(tt.depth_m[p], 1.0f);
      EXPECT_FLOAT_EQ(tt.amplitude[p], 1.0f);
      EXPECT_FLOAT_EQ(tt.amplitude[tt.plane_size() + p], 0.25f);
    }
  }
  EXPECT_GT(two_path, 100);
  EXPECT_LT(two_path, 32 * 32 / 2);

  auto three = MakeBuiltinScene("three-bounce", Options32());
  ASSERT_TRUE(three.ok());
  const GroundTruth th = three->MakeGroundTruth();
  float min3 = 100, max3 = 0;
  for (std::size_t p = 0; p < th.plane_size(); ++p) {
    if (th.path_count[p] == 3) {
      EXPECT_FLOAT_EQ(th.depth_m[p], 1.0f);
      EXPECT_FLOAT_EQ(th.depth_m[th.plane_size() + p], 4.0f);
      EXPECT_FLOAT_EQ(th.amplitude[th.plane_size() + p], 0.25f);
      EXPECT_FLOAT_EQ(th.amplitude[2 * th.plane_size() + p], 0.0625f);
      min3 = std::min(min3, th.depth_m[2 * th.plane_size() + p]);
      max3 = std::max(max3, th.depth_m[2 * th.plane_size() + p]);
    }
  }
  EXPECT_LT(min3, 5.5f);  // the third bounce sweeps 5..15 m
  EXPECT_GT(max3, 14.5f);

  SceneOptions custom = Options32();
  custom.amplitude_ratios = {0.5, 0.1};
  custom.layer_depths_m = {2.0, 3.0};
  auto c = MakeBuiltinScene("three-bounce", custom);
  ASSERT_TRUE(c.ok());
  const GroundTruth ct = c->MakeGroundTruth();
  const std::size_t mid = 16 * 32 + 16;
  EXPECT_FLOAT_EQ(ct.depth_m[mid], 2.0f);
  EXPECT_FLOAT_EQ(ct.amplitude[ct.plane_size() + mid], 0.5f);
}

// Corner: the direct path is the first return; diffuse inter-reflections
// arrive later, are weaker, and bias the single-path estimate away from the
// direct depth (this is diffuse MPI) - most near where the walls meet, where
// each wall sees the other at close range (measured: ~8 cm there, ~2 cm at
// the image edges, noise-free matrix pencil P = 1).
TEST(SceneTest, CornerHasDiffuseInterReflections) {
  auto scene = MakeBuiltinScene("corner", Options32());
  ASSERT_TRUE(scene.ok());
  const GroundTruth truth = scene->MakeGroundTruth();
  ASSERT_TRUE(truth.has_diffuse);
  const auto& t = *scene->transient();
  double scale = 0;
  const PhasorCube cube = RenderAndDecode(*scene, &scale);
  auto estimator = MakeMatrixPencilEstimator(FrequencyPlan::Default());
  ASSERT_TRUE(estimator.ok());
  double bias_centre = 0, bias_edge = 0;
  for (int r = 0; r < 32; ++r) {
    for (int c = 0; c < 32; ++c) {
      const std::size_t p = r * 32 + c;
      const float direct = truth.depth_m[p];
      EXPECT_FLOAT_EQ(truth.first_return_depth_m[p], direct);
      EXPECT_FLOAT_EQ(truth.dominant_depth_m[p], direct);
      double indirect = 0, first_indirect = 1e9;
      for (int b = 0; b < t.bins; ++b) {
        const float v = t.values[p * t.bins + b];
        indirect += v;
        if (v > 0)
          first_indirect =
              std::min(first_indirect, DelayToDepth(t.bin_delay_s(b)));
      }
      EXPECT_GT(indirect, 0.0);
      EXPECT_LT(indirect, truth.amplitude[p]);
      EXPECT_GT(first_indirect, direct);
      PixelPaths out;
      ASSERT_TRUE(
          (*estimator)->Estimate(cube.data.col(p) / scale, 1, &out).ok());
      const double bias = out.depth_m[0] - direct;
      EXPECT_LT(std::abs(bias), 0.5);
      if (c >= 12 && c < 20) bias_centre += std::abs(bias) / (8 * 32);
      if (c < 4 || c >= 28) bias_edge += std::abs(bias) / (8 * 32);
    }
  }
  EXPECT_GT(bias_centre, 2 * bias_edge);
  EXPECT_GT(bias_centre, 0.03);
  // The direct depth: 4 m at the corner line, nearer toward the edges.
  EXPECT_NEAR(truth.depth_m[16 * 32 + 16], 4.0, 0.15);
  EXPECT_LT(truth.depth_m[16 * 32], 3.0);
}

TEST(SceneTest, UnknownSceneAndBadOptionsAreNamed) {
  auto unknown = MakeBuiltinScene("kitchen", Options32());
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("unknown scene 'kitchen'"),
            std::string::npos);
  EXPECT_NE(unknown.status().message().find("three-bounce"), std::string::npos);
  SceneOptions o = Options32();
  o.amplitude_ratios = {1.5};
  EXPECT_FALSE(MakeBuiltinScene("two-bounce", o).ok());
  o = Options32();
  o.layer_depths_m = {1.0};
  auto few = MakeBuiltinScene("three-bounce", o);
  ASSERT_FALSE(few.ok());
  EXPECT_NE(few.status().message().find("needs 2 layer depths"),
            std::string::npos);
  o = Options32();
  o.plane_depth_m = 40.0;
  EXPECT_FALSE(MakeBuiltinScene("plane", o).ok());
  o = Options32();
  o.macro_rows = 0;
  EXPECT_FALSE(MakeBuiltinScene("ramp", o).ok());
}

TEST(SceneTest, PathEditingValidates) {
  Scene scene = Scene::Create("s", 2, 2, 2).value();
  EXPECT_FALSE(scene.AddPath(2, 0, {1, 1}).ok());
  EXPECT_FALSE(scene.AddPath(0, 0, {-1, 1}).ok());
  EXPECT_FALSE(scene.AddPath(0, 0, {1, NAN}).ok());
  EXPECT_TRUE(scene.AddPath(0, 0, {5, 1}).ok());
  EXPECT_TRUE(scene.AddPath(0, 0, {2, 0.5}).ok());
  EXPECT_FALSE(scene.AddPath(0, 0, {3, 0.5}).ok());  // max_paths 2
  ASSERT_EQ(scene.path_count(0, 0), 2);
  EXPECT_EQ(scene.paths(0, 0)[0].depth_m, 2.0);  // sorted
  EXPECT_FALSE(Scene::Create("s", 1, 1, kMaxScenePaths + 1).ok());
  TransientProfiles t;
  t.bins = 4;
  t.bin_width_s = 1e-10;
  t.values.assign(3 * 4, 0.0f);
  auto wrong = scene.SetTransient(t);
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.message().find("needs 16"), std::string::npos)
      << wrong.message();
  t.values.assign(16, 1.0f);
  t.values[5] = -1.0f;
  auto negative = scene.SetTransient(t);
  ASSERT_FALSE(negative.ok());
  EXPECT_NE(negative.message().find("pixel (0, 1) bin 1"), std::string::npos)
      << negative.message();
}

// A transient cube (.npy) renders to the convolution of each profile with
// the correlation, i.e. decodes to its discrete Fourier coefficients.
TEST(SceneTest, TransientCubeFromNpyRendersItsFourierCoefficients) {
  const int rows = 4, cols = 6, bins = 300;
  const double width = 33.33e-12;
  std::vector<float> cube(rows * cols * bins, 0.0f);
  for (int p = 0; p < rows * cols; ++p) {
    const int peak = 40 + 7 * p;  // a direct peak plus a diffuse tail
    cube[p * bins + peak] = 1.0f;
    for (int b = peak + 1; b < bins; ++b) {
      cube[p * bins + b] = 0.002f * std::exp(-(b - peak) / 60.0f);
    }
  }
  const std::vector<std::int64_t> shape = {rows, cols, bins};
  ASSERT_TRUE(io::WriteNpyFloat32(TempPath("cube.npy"), shape, cube).ok());
  auto scene = LoadTransientScene(TempPath("cube.npy"), width);
  ASSERT_TRUE(scene.ok()) << scene.status().ToString();
  EXPECT_EQ(scene->rows(), rows);
  EXPECT_EQ(scene->cols(), cols);
  const GroundTruth truth = scene->MakeGroundTruth();
  EXPECT_EQ(truth.path_count[0], 0);
  EXPECT_NEAR(
      truth.first_return_depth_m[0], DelayToDepth((40 + 0.5) * width), 1e-6);
  EXPECT_NEAR(
      truth.dominant_depth_m[5], DelayToDepth((40 + 35 + 0.5) * width), 1e-6);
  double scale = 0;
  const PhasorCube decoded = RenderAndDecode(*scene, &scale);
  const PhasorMatrix ideal =
      scale * scene->IdealPhasors(FrequencyPlan::Default()).data;
  EXPECT_LT((decoded.data - ideal).cwiseAbs().maxCoeff(),
            1e-5 * ideal.cwiseAbs().maxCoeff());
  // The direct peak dominates: single-path retrieval lands near it.
  auto estimator = MakeMatrixPencilEstimator(FrequencyPlan::Default());
  PixelPaths out;
  ASSERT_TRUE(
      (*estimator)->Estimate(decoded.data.col(0) / scale, 1, &out).ok());
  EXPECT_NEAR(out.depth_m[0], truth.first_return_depth_m[0], 0.2);
}

TEST(SceneTest, BadTransientCubesAreNamed) {
  const std::vector<std::int64_t> shape2 = {4, 6};
  ASSERT_TRUE(io::WriteNpyFloat32(
                  TempPath("rank2.npy"), shape2, std::vector<float>(24, 1.0f))
                  .ok());
  auto rank = LoadTransientScene(TempPath("rank2.npy"), 1e-10);
  ASSERT_FALSE(rank.ok());
  EXPECT_NE(
      rank.status().message().find("shape (4, 6), expected (rows, cols, bins)"),
      std::string::npos)
      << rank.status().message();

  const std::vector<std::int64_t> shape3 = {2, 2, 3};
  ASSERT_TRUE(io::WriteNpyUint8(
                  TempPath("u8.npy"), shape3, std::vector<std::uint8_t>(12, 1))
                  .ok());
  auto dtype = LoadTransientScene(TempPath("u8.npy"), 1e-10);
  ASSERT_FALSE(dtype.ok());
  EXPECT_NE(
      dtype.status().message().find("dtype uint8, expected float32 or float64"),
      std::string::npos)
      << dtype.status().message();

  std::vector<double> negative(12, 1.0);
  negative[7] = -2.0;
  ASSERT_TRUE(io::WriteNpyFloat64(TempPath("neg.npy"), shape3, negative).ok());
  auto neg = LoadTransientScene(TempPath("neg.npy"), 1e-10);
  ASSERT_FALSE(neg.ok());
  EXPECT_NE(neg.status().message().find("pixel (1, 0) bin 1"),
            std::string::npos)
      << neg.status().message();

  ASSERT_TRUE(io::WriteNpyFloat32(
                  TempPath("ok.npy"), shape3, std::vector<float>(12, 1.0f))
                  .ok());
  auto width = LoadTransientScene(TempPath("ok.npy"), 0.0);
  ASSERT_FALSE(width.ok());
  EXPECT_NE(width.status().message().find("bin width"), std::string::npos);
  ASSERT_TRUE(io::WriteNpyFloat32(
                  TempPath("zero.npy"), shape3, std::vector<float>(12, 0.0f))
                  .ok());
  EXPECT_FALSE(LoadTransientScene(TempPath("zero.npy"), 1e-10).ok());
  EXPECT_FALSE(LoadTransientScene(TempPath("missing.npy"), 1e-10).ok());
}

}  // namespace
}  // namespace tof::sim
