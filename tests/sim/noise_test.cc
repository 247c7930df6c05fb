// Noise statistics, saturation, quantisation, FPN and the target-SNR mode.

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

// Temporal mean and variance of every output sample over `frames` frames.
void TemporalStats(const SensorModel& model,
                   const Scene& scene,
                   int frames,
                   std::vector<double>* mean,
                   std::vector<double>* var) {
  auto clean = model.RenderClean(scene);
  ASSERT_TRUE(clean.ok());
  std::vector<float> samples;
  std::vector<double> sum, sum2;
  for (int f = 0; f < frames; ++f) {
    ASSERT_TRUE(model.Finish(*clean, f, &samples).ok());
    if (sum.empty()) {
      sum.assign(samples.size(), 0.0);
      sum2.assign(samples.size(), 0.0);
    }
    for (std::size_t i = 0; i < samples.size(); ++i) {
      sum[i] += samples[i];
      sum2[i] += static_cast<double>(samples[i]) * samples[i];
    }
  }
  mean->resize(sum.size());
  var->resize(sum.size());
  for (std::size_t i = 0; i < sum.size(); ++i) {
    (*mean)[i] = sum[i] / frames;
    (*var)[i] = (sum2[i] - frames * (*mean)[i] * (*mean)[i]) / (frames - 1);
  }
}

// Sample variance = shot (Poisson: the expected electrons) + read^2, in
// electrons. Tolerance: the mean ratio over 4096 samples x 200 frames has a
// relative standard error of sqrt(2/199/4096) = 0.16 %; we allow 1.5 %.
TEST(NoiseTest, SampleVarianceIsShotPlusRead) {
  const SensorConfig config = SmallConfig(32, 32);
  NoiseConfig noise;
  noise.output_units = OutputUnits::kElectrons;
  noise.full_well_electrons = 0.0;  // no clipping
  noise.read_noise_electrons = 40.0;
  const SensorModel model =
      MakeModel(config, CorrelationModel::Ideal(config.plan), noise);
  const Scene scene = RandomScene(8, 8, 1);
  auto clean = model.RenderClean(scene);
  ASSERT_TRUE(clean.ok());
  std::vector<double> mean, var;
  TemporalStats(model, scene, 200, &mean, &var);
  double ratio = 0.0, mean_error = 0.0;
  for (std::size_t i = 0; i < var.size(); ++i) {
    const double expected_var = clean->electrons[i] + 40.0 * 40.0;
    ratio += var[i] / expected_var;
    mean_error +=
        (mean[i] - clean->electrons[i]) / std::sqrt(expected_var / 200);
  }
  ratio /= var.size();
  mean_error /= var.size();
  EXPECT_NEAR(ratio, 1.0, 0.015);
  // The temporal mean is unbiased (z-score averaged over samples ~ N(0, 1/64)).
  EXPECT_NEAR(mean_error, 0.0, 0.1);
}

// Read noise alone (no shot noise) and a low-light exact-Poisson regime.
TEST(NoiseTest, ReadNoiseOnlyAndLowLightPoisson) {
  const SensorConfig config = SmallConfig(16, 16);
  NoiseConfig read_only = NoiseConfig::Ideal();
  read_only.read_noise_electrons = 12.0;
  const SensorModel model =
      MakeModel(config, CorrelationModel::Ideal(config.plan), read_only);
  std::vector<double> mean, var;
  TemporalStats(model, PlaneScene(4, 4, 5.0), 400, &mean, &var);
  double avg = 0.0;
  for (double v : var) avg += v / var.size();
  EXPECT_NEAR(avg, 144.0, 144.0 * 0.03);

  // ~10 e- per tap: Knuth's exact Poisson; variance == mean.
  SensorConfig dim = SmallConfig(16, 16);
  dim.signal_rate_e_per_s = 4.0e5;  // 20 e- per subframe
  NoiseConfig shot = NoiseConfig::Ideal();
  shot.shot_noise = true;
  const SensorModel dim_model =
      MakeModel(dim, CorrelationModel::Ideal(dim.plan), shot);
  TemporalStats(dim_model, PlaneScene(4, 4, 5.0), 400, &mean, &var);
  double mean_sum = 0.0, var_sum = 0.0;
  for (std::size_t i = 0; i < var.size(); ++i) {
    mean_sum += mean[i];
    var_sum += var[i];
  }
  EXPECT_NEAR(var_sum / mean_sum, 1.0, 0.03);
  EXPECT_NEAR(mean_sum / mean.size(), 10.0, 0.1);
}

// The phasor's noise power is the sum of its four taps' variances.
TEST(NoiseTest, PhasorNoiseIsTheSumOfTapVariances) {
  const SensorConfig config = SmallConfig(16, 16);
  NoiseConfig noise;
  noise.output_units = OutputUnits::kElectrons;
  noise.full_well_electrons = 0.0;
  const SensorModel model =
      MakeModel(config, CorrelationModel::Ideal(config.plan), noise);
  const Scene scene = PlaneScene(4, 4, 6.0);
  auto clean = model.RenderClean(scene);
  ASSERT_TRUE(clean.ok());
  double expected = 0.0;  // summed over subpixels
  for (float e : clean->electrons) expected += e + 25.0;
  std::vector<float> samples;
  double noise_power = 0.0;
  const int frames = 300;
  std::vector<float> clean_samples(clean->electrons.begin(),
                                   clean->electrons.end());
  auto reference =
      Decode({config.rows, config.cols, config.layout, clean_samples},
             config.tile,
             config.plan);
  ASSERT_TRUE(reference.ok());
  for (int f = 0; f < frames; ++f) {
    ASSERT_TRUE(model.Finish(*clean, f, &samples).ok());
    auto cube = Decode({config.rows, config.cols, config.layout, samples},
                       config.tile,
                       config.plan);
    ASSERT_TRUE(cube.ok());
    noise_power += (cube->data - reference->data).squaredNorm();
  }
  noise_power /= frames;
  EXPECT_NEAR(noise_power / expected, 1.0, 0.03);
}

TEST(NoiseTest, FullWellSaturatesAndAdcClipsAtTheTopCode) {
  const SensorConfig config = SmallConfig(16, 16);
  NoiseConfig noise;  // defaults: 100 ke- full well, 12-bit ADC
  const SensorModel model =
      MakeModel(config, CorrelationModel::Ideal(config.plan), noise);
  // Amplitude 12 -> 240 ke- per subframe: every tap over full well except
  // where the correlation sends almost nothing to it.
  auto frame = model.Render(PlaneScene(4, 4, 0.0, 12.0), 0);
  ASSERT_TRUE(frame.ok());
  const float top = 4095.0f;
  int at_top = 0;
  for (float v : frame->samples) {
    EXPECT_LE(v, top);
    EXPECT_GE(v, 0.0f);
    EXPECT_EQ(v, std::round(v));  // codes are integers
    at_top += v == top;
  }
  // At depth 0 tap A of subframe 1 gets (1 + cos 0)/2 = all of 240 ke-.
  EXPECT_GT(at_top, 256 / 2);
  // The phasor of a saturated pixel is compressed: |X| < the unsaturated scale.
  auto cube = Decode(frame->view(), config.tile, config.plan);
  ASSERT_TRUE(cube.ok());
  const double unsaturated = 12.0 * model.ExpectedPhasorScale();
  EXPECT_LT(std::abs(cube->data(0, 0)), 0.5 * unsaturated);
}

TEST(NoiseTest, QuantisationIsRoundingToTheAdcGain) {
  const SensorConfig config = SmallConfig(16, 16);
  NoiseConfig noise = NoiseConfig::Ideal();
  noise.output_units = OutputUnits::kAdcCodes;
  noise.adc_bits = 10;
  noise.adc_gain_e_per_code = 25.0;
  const SensorModel model =
      MakeModel(config, CorrelationModel::Ideal(config.plan), noise);
  const Scene scene = RandomScene(4, 4, 8);
  auto clean = model.RenderClean(scene);
  auto frame = model.Render(scene, 0);
  ASSERT_TRUE(clean.ok() && frame.ok());
  for (std::size_t i = 0; i < frame->samples.size(); ++i) {
    const double expected =
        std::min(1023.0, std::nearbyint(clean->electrons[i] / 25.0));
    EXPECT_EQ(frame->samples[i], expected) << i;
  }
  EXPECT_DOUBLE_EQ(model.ExpectedPhasorScale(),
                   config.signal_electrons() / 25.0);

  // Differential output: a signed ADC, clipped to [-2^(b-1), 2^(b-1) - 1].
  SensorConfig diff = SmallConfig(16, 16, SampleLayout::kDifferential);
  noise.adc_gain_e_per_code = 10.0;  // 20 ke- -> 2000 codes > 511
  const SensorModel diff_model =
      MakeModel(diff, CorrelationModel::Ideal(diff.plan), noise);
  // Half the 4 MHz range: odd l see cos(l pi) = -1, even l +1.
  auto dframe =
      diff_model.Render(PlaneScene(4, 4, 0.5 * UnambiguousRange(4e6)), 0);
  ASSERT_TRUE(dframe.ok());
  float lo = 0, hi = 0;
  for (float v : dframe->samples) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    EXPECT_EQ(v, std::round(v));
  }
  EXPECT_EQ(hi, 511.0f);
  EXPECT_EQ(lo, -512.0f);
}

TEST(NoiseTest, FixedPatternNoiseIsFixedAndSeeded) {
  const SensorConfig config = SmallConfig(16, 16);
  NoiseConfig noise = NoiseConfig::Ideal();
  noise.prnu_sigma = 0.02;
  noise.dsnu_sigma_electrons = 30.0;
  const SensorModel a =
      MakeModel(config, CorrelationModel::Ideal(config.plan), noise);
  const SensorModel b =
      MakeModel(config, CorrelationModel::Ideal(config.plan), noise);
  EXPECT_EQ(a.fpn_gain(), b.fpn_gain());
  EXPECT_EQ(a.fpn_offset(), b.fpn_offset());
  double g_mean = 0, g_var = 0, o_var = 0;
  for (float g : a.fpn_gain()) g_mean += g / a.fpn_gain().size();
  for (float g : a.fpn_gain())
    g_var += (g - g_mean) * (g - g_mean) / a.fpn_gain().size();
  for (float o : a.fpn_offset()) o_var += o * o / a.fpn_offset().size();
  EXPECT_NEAR(std::sqrt(g_var), 0.02, 0.003);
  EXPECT_NEAR(std::sqrt(o_var), 30.0, 4.0);
  // Frame-independent: frames 0 and 5 are identical without temporal noise.
  const Scene scene = PlaneScene(4, 4, 2.0);
  EXPECT_EQ(a.Render(scene, 0)->samples, a.Render(scene, 5)->samples);
  noise.fpn_seed = 99;
  const SensorModel c =
      MakeModel(config, CorrelationModel::Ideal(config.plan), noise);
  EXPECT_NE(a.fpn_gain(), c.fpn_gain());
  // The offsets show up in the clean frame: tap sum of subpixel 0's subframe 1
  // is g_A (S/2 (1 + c)) + g_B (S/2 (1 - c)) + o_A + o_B.
  auto clean = a.RenderClean(scene);
  ASSERT_TRUE(clean.ok());
  const double c0 =
      std::cos(a.config().plan.angular_frequency(0) * DepthToDelay(2.0));
  const double s_half = 0.5 * config.signal_electrons();
  EXPECT_NEAR(clean->electrons[0],
              a.fpn_gain()[0] * s_half * (1 + c0) + a.fpn_offset()[0],
              0.05);
  EXPECT_NEAR(clean->electrons[1],
              a.fpn_gain()[1] * s_half * (1 - c0) + a.fpn_offset()[1],
              0.05);
}

TEST(NoiseTest, AmbientAndDarkRaiseTheTapsButCancelInThePhasor) {
  const SensorConfig config = SmallConfig(16, 16);
  NoiseConfig noise = NoiseConfig::Ideal();
  noise.ambient_rate_e_per_s = 1.0e8;  // 5000 e- per subframe
  noise.dark_rate_e_per_s = 4.0e6;     // 200 e- per tap
  const SensorModel lit =
      MakeModel(config, CorrelationModel::Ideal(config.plan), noise);
  const SensorModel dark = MakeModel(
      config, CorrelationModel::Ideal(config.plan), NoiseConfig::Ideal());
  const Scene scene = RandomScene(4, 4, 4);
  auto a = lit.Render(scene, 0);
  auto b = dark.Render(scene, 0);
  ASSERT_TRUE(a.ok() && b.ok());
  for (std::size_t i = 0; i < a->samples.size(); ++i) {
    EXPECT_NEAR(a->samples[i] - b->samples[i], 2500.0 + 200.0, 0.01);
  }
  auto xa = Decode(a->view(), config.tile, config.plan);
  auto xb = Decode(b->view(), config.tile, config.plan);
  EXPECT_LT((xa->data - xb->data).cwiseAbs().maxCoeff(), 0.05);
}

struct SnrCase {
  double snr_db;
  SampleLayout layout;
};

class TargetSnrTest : public ::testing::TestWithParam<SnrCase> {};

// Measured per-coefficient SNR (definition in noise_model.h) over 800 frames
// of every macro-pixel is within 0.2 dB of the target (the estimate's
// standard error is 10 log10(1 + 1/sqrt(800 * 16)) = 0.038 dB per
// macro-pixel), and the mean over macro-pixels within 0.05 dB.
TEST_P(TargetSnrTest, MeasuredSnrMatchesTarget) {
  const SensorConfig config = SmallConfig(16, 16, GetParam().layout);
  const SensorModel model =
      MakeModel(config,
                CorrelationModel::Ideal(config.plan),
                NoiseConfig::TargetSnr(GetParam().snr_db, 5));
  const SensorModel clean_model = MakeModel(
      config, CorrelationModel::Ideal(config.plan), NoiseConfig::Ideal());
  const Scene scene = RandomScene(4, 4, 21);
  auto reference =
      Decode(clean_model.Render(scene, 0)->view(), config.tile, config.plan);
  ASSERT_TRUE(reference.ok());
  auto clean = model.RenderClean(scene);
  ASSERT_TRUE(clean.ok());
  std::vector<float> samples;
  Eigen::VectorXd noise = Eigen::VectorXd::Zero(16);
  const int frames = 800;
  for (int f = 0; f < frames; ++f) {
    ASSERT_TRUE(model.Finish(*clean, f, &samples).ok());
    auto cube = Decode({config.rows, config.cols, config.layout, samples},
                       config.tile,
                       config.plan);
    ASSERT_TRUE(cube.ok());
    noise +=
        (cube->data - reference->data).cwiseAbs2().colwise().sum().transpose();
  }
  double mean_snr = 0.0;
  for (int p = 0; p < 16; ++p) {
    const double signal = reference->data.col(p).squaredNorm();
    const double snr = 10 * std::log10(signal / (noise(p) / frames));
    EXPECT_NEAR(snr, GetParam().snr_db, 0.2) << "macro-pixel " << p;
    mean_snr += snr / 16;
  }
  EXPECT_NEAR(mean_snr, GetParam().snr_db, 0.05);
}

INSTANTIATE_TEST_SUITE_P(
    Levels,
    TargetSnrTest,
    ::testing::Values(SnrCase{10.0, SampleLayout::kFourTap},
                      SnrCase{30.0, SampleLayout::kFourTap},
                      SnrCase{20.0, SampleLayout::kDifferential}));

TEST(NoiseTest, InvalidNoiseConfigsAreNamed) {
  NoiseConfig n;
  n.read_noise_electrons = -1;
  EXPECT_NE(n.Validate().message().find("read_noise_electrons"),
            std::string::npos);
  n = NoiseConfig{};
  n.target_snr_db = INFINITY;
  EXPECT_FALSE(n.Validate().ok());
  n = NoiseConfig{};
  n.full_well_electrons = 0;
  EXPECT_NE(n.Validate().message().find("adc_gain_e_per_code"),
            std::string::npos);
  EXPECT_TRUE(NoiseConfig::TargetSnr(20).Validate().ok());
}

}  // namespace
}  // namespace tof::sim
