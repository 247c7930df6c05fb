// The simulated calibration sweep, and self-compensation built from it
// (paper sec. IV-A) removing the harmonic-distortion wiggle.

#include "tof/sim/calibration_sweep.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/sim_test_util.h"
#include "tof/baseline_estimator.h"
#include "tof/decode.h"
#include "tof/matrix_pencil.h"
#include "tof/self_compensation.h"
#include "tof/units.h"

namespace tof::sim {
namespace {

using testing::MakeModel;
using testing::PlaneScene;
using testing::SmallConfig;

TEST(CalibrationSweepTest, IdealSweepIsTheScaledPartialDft) {
  const SensorConfig config = SmallConfig();
  const SensorModel model = MakeModel(
      config, CorrelationModel::Ideal(config.plan), NoiseConfig::Ideal());
  SweepOptions options;
  options.target_amplitude = 0.5;
  auto sweep = SimulateSweep(model, options);
  ASSERT_TRUE(sweep.ok()) << sweep.status().ToString();
  ASSERT_EQ(sweep->delays_s.size(), 201u);
  EXPECT_NEAR(sweep->delays_s[1] - sweep->delays_s[0], 250e-9 / 201, 1e-18);
  ASSERT_EQ(sweep->measured.rows(), 16);
  ASSERT_EQ(sweep->measured.cols(), 201);
  const PhasorMatrix ideal = IdealSensingMatrix(config.plan, sweep->delays_s);
  // Per unit amplitude: S * Phi_I.
  EXPECT_LT((sweep->measured / model.ExpectedPhasorScale() - ideal)
                .cwiseAbs()
                .maxCoeff(),
            2e-6);
}

TEST(CalibrationSweepTest, BadOptionsAreNamed) {
  const SensorConfig config = SmallConfig();
  const SensorModel model = MakeModel(
      config, CorrelationModel::Ideal(config.plan), NoiseConfig::Ideal());
  SweepOptions o;
  o.steps = 1;
  EXPECT_NE(SimulateSweep(model, o).status().message().find("at least 2 steps"),
            std::string::npos);
  o = SweepOptions{};
  o.step_s = -1e-9;
  EXPECT_FALSE(SimulateSweep(model, o).ok());
  o = SweepOptions{};
  o.roi_macro_rows = 9;
  EXPECT_NE(SimulateSweep(model, o).status().message().find("exceeds"),
            std::string::npos);
  o = SweepOptions{};
  o.target_amplitude = 0;
  EXPECT_FALSE(SimulateSweep(model, o).ok());
  o = SweepOptions{};
  o.step_s = 1e-6;  // 201 us: > 100 periods
  EXPECT_FALSE(SimulateSweep(model, o).ok());
}

struct DepthErrors {
  double raw_rms = 0, sc_rms = 0;
  std::vector<double> phases, raw_errors;
};

// Depth errors of single targets at `n` off-grid depths over the whole range,
// rendered noise-free through `correlation`, estimated raw and after C.
DepthErrors MeasureErrors(const SensorConfig& config,
                          const CorrelationModel& correlation,
                          const PhasorMatrix& c,
                          const Estimator& estimator,
                          int n) {
  const SensorModel model =
      MakeModel(config, correlation, NoiseConfig::Ideal());
  const double range = config.plan.unambiguous_range_m();
  DepthErrors out;
  for (int k = 0; k < n; ++k) {
    const double depth = (k + 0.37) * range / n;
    auto frame = model.Render(
        PlaneScene(config.macro_rows(), config.macro_cols(), depth), 0);
    auto cube = Decode(frame->view(), config.tile, config.plan);
    EXPECT_TRUE(cube.ok());
    const PhasorVector x = cube->data.col(0);
    PixelPaths raw, sc;
    EXPECT_TRUE(estimator.Estimate(x, 1, &raw).ok());
    EXPECT_TRUE(estimator.Estimate(c * x, 1, &sc).ok());
    const double e_raw = std::remainder(raw.depth_m[0] - depth, range);
    const double e_sc = std::remainder(sc.depth_m[0] - depth, range);
    out.raw_rms += e_raw * e_raw / n;
    out.sc_rms += e_sc * e_sc / n;
    out.phases.push_back(kTwoPi * depth / range);
    out.raw_errors.push_back(e_raw);
  }
  out.raw_rms = std::sqrt(out.raw_rms);
  out.sc_rms = std::sqrt(out.sc_rms);
  return out;
}

// Harmonic distortion with an alias on a measured frequency: a 3 % 5th
// harmonic in every subpixel (h = 5 = 4k+1 lands on +5 l, see
// correlation_model.h). Through the four-bucket method at 4 MHz it causes
// the classic wiggling error with 4 cycles per unambiguous range; C built
// from the simulator's own noisy sweep (realistic noise, 12-bit ADC) removes
// it: error with SC at least 3x lower than without.
TEST(SelfCompensationFromSweepTest, RemovesTheHarmonicWiggle) {
  const SensorConfig config = SmallConfig();
  std::vector<HarmonicTerm> terms;
  for (int l = 1; l <= 16; ++l) terms.push_back({l, 5, 0.03, 0.4 * l});
  const auto correlation =
      CorrelationModel::WithHarmonics(config.plan, terms, config.pulse_width_s)
          .value();
  const SensorModel sensor = MakeModel(config, correlation, NoiseConfig{});
  auto sweep = SimulateSweep(sensor, SweepOptions{});
  ASSERT_TRUE(sweep.ok()) << sweep.status().ToString();
  auto c = BuildSelfCompensation(config.plan, sweep->measured, sweep->delays_s);
  ASSERT_TRUE(c.ok()) << c.status().ToString();

  auto baseline = MakeBaselineEstimator(config.plan);
  ASSERT_TRUE(baseline.ok());
  const DepthErrors e = MeasureErrors(config, correlation, *c, **baseline, 97);
  std::printf("baseline: raw RMS %.4f m, with SC %.4f m (%.1fx)\n",
              e.raw_rms,
              e.sc_rms,
              e.raw_rms / e.sc_rms);
  EXPECT_GT(e.raw_rms, 0.05);  // a visible wiggle: ~0.03 rad -> ~12 cm rms
  EXPECT_LT(3.0 * e.sc_rms, e.raw_rms);
  // The raw error is the wiggle: explained by sin/cos(4 phi) to > 90 %.
  double ss = 0, cs = 0, sn = 0, total = 0;
  for (std::size_t k = 0; k < e.phases.size(); ++k) {
    cs += e.raw_errors[k] * std::cos(4 * e.phases[k]);
    sn += e.raw_errors[k] * std::sin(4 * e.phases[k]);
    total += e.raw_errors[k] * e.raw_errors[k];
  }
  ss = 2.0 * (cs * cs + sn * sn) / e.phases.size();
  EXPECT_GT(ss / total, 0.9);
}

// The realistic sensor (harmonics + driver low-pass + skew, i.e. an IRF):
// the matrix pencil's raw error is dominated by the per-frequency phase
// shifts; SC from the simulated sweep removes them (>= 3x).
TEST(SelfCompensationFromSweepTest, RealisticSensorMatrixPencil) {
  const SensorConfig config = SmallConfig();
  const auto correlation =
      CorrelationModel::Realistic(config.plan, config.pulse_width_s).value();
  const SensorModel sensor = MakeModel(config, correlation, NoiseConfig{});
  SweepOptions options;
  options.frames_per_step = 2;
  auto sweep = SimulateSweep(sensor, options);
  ASSERT_TRUE(sweep.ok());
  auto c = BuildSelfCompensation(config.plan, sweep->measured, sweep->delays_s);
  ASSERT_TRUE(c.ok());
  auto mp = MakeMatrixPencilEstimator(config.plan);
  ASSERT_TRUE(mp.ok());
  const DepthErrors e = MeasureErrors(config, correlation, *c, **mp, 61);
  std::printf(
      "matrix pencil, realistic IRF: raw RMS %.4f m, with SC %.4f m (%.1fx)\n",
      e.raw_rms,
      e.sc_rms,
      e.raw_rms / e.sc_rms);
  EXPECT_LT(3.0 * e.sc_rms, e.raw_rms);
  EXPECT_LT(e.sc_rms, 0.02);
}

}  // namespace
}  // namespace tof::sim
