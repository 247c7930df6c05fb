#include "tof/sim/sensor_model.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/sim_test_util.h"
#include "tof/decode.h"
#include "tof/units.h"

namespace tof::sim {
namespace {

using testing::MakeModel;
using testing::PlaneScene;
using testing::RandomScene;
using testing::SmallConfig;

// Largest |a - b| / max|b| over the cube.
double RelativeError(const PhasorMatrix& a, const PhasorMatrix& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

class IdealDecodeTest : public ::testing::TestWithParam<SampleLayout> {};

// The core requirement: a noise-free ideal frame decodes (core) exactly to
// the analytic phasors S sum_k a_k exp(-j w_l t_k).
TEST_P(IdealDecodeTest, NoiseFreeFrameDecodesToAnalyticPhasors) {
  const SensorConfig config = SmallConfig(32, 24, GetParam());
  const SensorModel model = MakeModel(
      config, CorrelationModel::Ideal(config.plan), NoiseConfig::Ideal());
  const Scene scene = RandomScene(8, 6, 42);
  auto frame = model.Render(scene, 0);
  ASSERT_TRUE(frame.ok()) << frame.status().ToString();
  EXPECT_EQ(frame->samples.size(), 32u * 24u * SamplesPerSubpixel(GetParam()));
  auto cube = Decode(frame->view(), config.tile, config.plan);
  ASSERT_TRUE(cube.ok()) << cube.status().ToString();
  const PhasorCube ideal = scene.IdealPhasors(config.plan);
  EXPECT_DOUBLE_EQ(model.ExpectedPhasorScale(), config.signal_electrons());
  // float32 samples of ~2e4 e-: relative rounding ~1e-7.
  EXPECT_LT(RelativeError(cube->data, model.ExpectedPhasorScale() * ideal.data),
            2e-6);
}

INSTANTIATE_TEST_SUITE_P(Layouts,
                         IdealDecodeTest,
                         ::testing::Values(SampleLayout::kFourTap,
                                           SampleLayout::kDifferential));

TEST(SensorModelTest, FinitePulseScalesEachFrequencyByItsGain) {
  const SensorConfig config = SmallConfig();
  const auto corr = CorrelationModel::FinitePulse(config.plan, 5e-9).value();
  const SensorModel model = MakeModel(config, corr, NoiseConfig::Ideal());
  const Scene scene = RandomScene(4, 4, 3);
  auto cube = Decode(model.Render(scene, 0)->view(), config.tile, config.plan);
  ASSERT_TRUE(cube.ok());
  PhasorMatrix expected = scene.IdealPhasors(config.plan).data;
  for (int i = 0; i < config.plan.size(); ++i) {
    expected.row(i) *= corr.FundamentalGain(i) * config.signal_electrons();
  }
  EXPECT_LT(RelativeError(cube->data, expected), 2e-6);
}

// With harmonics the frame must agree with the model's own four-bucket
// response (rendering and the model's algebra are independent code paths:
// table lookup vs. Fourier series).
TEST(SensorModelTest, DistortedFrameMatchesTheModelResponse) {
  const SensorConfig config = SmallConfig();
  const auto corr = CorrelationModel::Realistic(config.plan, 5e-9).value();
  const SensorModel model = MakeModel(config, corr, NoiseConfig::Ideal());
  const Scene scene = RandomScene(4, 4, 11);
  auto cube = Decode(model.Render(scene, 0)->view(), config.tile, config.plan);
  ASSERT_TRUE(cube.ok());
  PhasorMatrix expected = PhasorMatrix::Zero(config.plan.size(), 16);
  for (int p = 0; p < 16; ++p) {
    for (const ScenePath& path : scene.paths(p / 4, p % 4)) {
      for (int i = 0; i < config.plan.size(); ++i) {
        expected(i, p) +=
            config.signal_electrons() * path.amplitude *
            corr.FourBucketResponse(i, DepthToDelay(path.depth_m));
      }
    }
  }
  EXPECT_LT(RelativeError(cube->data, expected), 2e-6);
}

TEST(SensorModelTest, RejectsBadConfigurationsWithNamedFields) {
  SensorConfig config = SmallConfig(18, 16);
  auto bad = SensorModel::Create(
      config, CorrelationModel::Ideal(config.plan), NoiseConfig::Ideal());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find(
                "rows 18 is not a multiple of the tile height 4"),
            std::string::npos)
      << bad.status().message();
  config = SmallConfig(16, 10);
  bad = SensorModel::Create(
      config, CorrelationModel::Ideal(config.plan), NoiseConfig::Ideal());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("cols 10"), std::string::npos);
  config = SmallConfig();
  config.exposure_s = 0;
  EXPECT_FALSE(SensorModel::Create(config,
                                   CorrelationModel::Ideal(config.plan),
                                   NoiseConfig::Ideal())
                   .ok());
  config = SmallConfig();
  config.plan = FrequencyPlan::FirstHarmonics(8).value();
  auto mismatch = SensorModel::Create(
      config, CorrelationModel::Ideal(config.plan), NoiseConfig::Ideal());
  ASSERT_FALSE(mismatch.ok());
  EXPECT_NE(mismatch.status().message().find("tile"), std::string::npos)
      << mismatch.status().message();
  config = SmallConfig();
  auto plan8 = FrequencyPlan::FirstHarmonics(8).value();
  auto corr_mismatch = SensorModel::Create(
      config, CorrelationModel::Ideal(plan8), NoiseConfig::Ideal());
  ASSERT_FALSE(corr_mismatch.ok());
  NoiseConfig noise;
  noise.adc_bits = 30;
  auto adc = SensorModel::Create(
      SmallConfig(), CorrelationModel::Ideal(config.plan), noise);
  ASSERT_FALSE(adc.ok());
  EXPECT_NE(adc.status().message().find("adc_bits 30"), std::string::npos);
}

TEST(SensorModelTest, LargeSensorsAndOtherTilesWork) {
  // 1024 x 1024 is accepted; a 2x4 tile with 8 frequencies renders.
  SensorConfig big = SmallConfig(1024, 1024);
  EXPECT_TRUE(big.Validate().ok());
  SensorConfig small = SmallConfig(8, 8);
  small.plan = FrequencyPlan::FirstHarmonics(8).value();
  small.tile = MosaicTile::ForPlan(small.plan, 2, 4).value();
  const SensorModel model = MakeModel(
      small, CorrelationModel::Ideal(small.plan), NoiseConfig::Ideal());
  const Scene scene = RandomScene(4, 2, 5);
  auto cube = Decode(model.Render(scene, 0)->view(), small.tile, small.plan);
  ASSERT_TRUE(cube.ok()) << cube.status().ToString();
  EXPECT_LT(RelativeError(
                cube->data,
                small.signal_electrons() * scene.IdealPhasors(small.plan).data),
            2e-6);
}

TEST(SensorModelTest, SceneSizeMismatchIsNamed) {
  const SensorConfig config = SmallConfig();
  const SensorModel model = MakeModel(
      config, CorrelationModel::Ideal(config.plan), NoiseConfig::Ideal());
  auto frame = model.Render(PlaneScene(5, 4, 3.0), 0);
  ASSERT_FALSE(frame.ok());
  EXPECT_NE(
      frame.status().message().find("5x4 macro-pixels, the sensor has 4x4"),
      std::string::npos)
      << frame.status().message();
}

TEST(SensorModelTest, RunsRepeatAndFramesDiffer) {
  const SensorConfig config = SmallConfig(32, 32);
  const SensorModel model =
      MakeModel(config, CorrelationModel::Ideal(config.plan), NoiseConfig{});
  const Scene scene = RandomScene(8, 8, 9);
  WorkerPool pool(2);
  auto a = model.Render(scene, 3);
  auto b = model.Render(scene, 3, &pool);
  auto c = model.Render(scene, 4);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(a->samples, b->samples);  // same seed and frame, any threads
  EXPECT_NE(a->samples, c->samples);  // another frame, other noise
  NoiseConfig other;
  other.seed = 2;
  const SensorModel reseeded =
      MakeModel(config, CorrelationModel::Ideal(config.plan), other);
  EXPECT_NE(reseeded.Render(scene, 3)->samples, a->samples);
}

}  // namespace
}  // namespace tof::sim
