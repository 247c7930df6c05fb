// Nonlinear least-squares polishing: exact recovery without noise, the
// keep-if-not-better contract, the restarts and their significance gate,
// wrapping, amplitude models, input errors.

#include "tof/path_polish.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <random>
#include <vector>

#include "tof/crlb.h"
#include "tof/units.h"

namespace tof {
namespace {

PhasorVector Model(const FrequencyPlan& plan,
                   const std::vector<double>& depths,
                   const std::vector<Complex>& amps) {
  PhasorVector x = PhasorVector::Zero(plan.size());
  for (int l = 0; l < plan.size(); ++l) {
    for (std::size_t k = 0; k < depths.size(); ++k) {
      x(l) +=
          amps[k] *
          std::polar(1.0, -plan.angular_frequency(l) * DepthToDelay(depths[k]));
    }
  }
  return x;
}

PixelPaths Start(const std::vector<double>& depths) {
  PixelPaths p;
  p.count = static_cast<int>(depths.size());
  for (int k = 0; k < p.count; ++k) {
    p.depth_m[k] = depths[k];
    p.amplitude[k] = -1.0;  // sentinel: polishing must overwrite it
  }
  p.residual = -1.0;
  return p;
}

TEST(PathPolishTest, RecoversNoiseFreePathsFromPerturbedStart) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const std::vector<std::vector<double>> depth_sets{
      {6.2}, {1.0, 4.0}, {1.0, 4.0, 7.0}, {2.5, 9.0, 21.0}};
  const std::vector<double> amp_values{1.0, 0.25, 1.0 / 16};
  for (const auto& depths : depth_sets) {
    std::vector<Complex> amps(amp_values.begin(),
                              amp_values.begin() + depths.size());
    const PhasorVector x = Model(plan, depths, amps);
    std::vector<double> start = depths;
    for (std::size_t k = 0; k < start.size(); ++k) {
      start[k] += (k % 2 ? -0.04 : 0.05);  // a few cm, as a pencil would be
    }
    PixelPaths paths = Start(start);
    ASSERT_TRUE(PolishPaths(plan, x, {}, &paths).ok());
    ASSERT_EQ(paths.count, static_cast<int>(depths.size()));
    for (std::size_t k = 0; k < depths.size(); ++k) {
      EXPECT_NEAR(paths.depth_m[k], depths[k], 1e-6) << "path " << k;
      EXPECT_NEAR(paths.amplitude[k], amp_values[k], 1e-6) << "path " << k;
    }
    EXPECT_LT(paths.residual, 1e-6);
    EXPECT_GE(paths.residual, 0.0);
  }
}

TEST(PathPolishTest, KeepsTheStartWhenTheFitCannotImprove) {
  // Two coincident starting depths: the amplitudes are not separable, the
  // start has no finite cost, so the estimator's answer must come back
  // untouched (bit for bit, amplitudes and residual included).
  const FrequencyPlan plan = FrequencyPlan::Default();
  const PhasorVector x = Model(plan, {1.0, 4.0}, {1.0, 0.25});
  PixelPaths paths = Start({2.5, 2.5});
  ASSERT_TRUE(PolishPaths(plan, x, {}, &paths).ok());
  EXPECT_EQ(paths.depth_m[0], 2.5);
  EXPECT_EQ(paths.depth_m[1], 2.5);
  EXPECT_EQ(paths.amplitude[0], -1.0);
  EXPECT_EQ(paths.residual, -1.0);
}

TEST(PathPolishTest, ExactStartStaysPut) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const std::vector<double> depths{1.0, 4.0};
  const PhasorVector x = Model(plan, depths, {1.0, 0.25});
  PixelPaths paths = Start(depths);
  ASSERT_TRUE(PolishPaths(plan, x, {}, &paths).ok());
  EXPECT_NEAR(paths.depth_m[0], 1.0, 1e-9);
  EXPECT_NEAR(paths.depth_m[1], 4.0, 1e-9);
}

TEST(PathPolishTest, ResidualRestartRecoversAMisplacedWeakPath) {
  // The weak path's start is 14 m off, in another basin: plain descent
  // cannot reach it, one restart round at the residual's peak does.
  const FrequencyPlan plan = FrequencyPlan::Default();
  const PhasorVector x = Model(plan, {2.0, 6.0}, {1.0, 0.25});
  PolishOptions local;
  local.residual_restarts = 0;
  PixelPaths plain = Start({2.03, 20.0});
  ASSERT_TRUE(PolishPaths(plan, x, local, &plain).ok());
  EXPECT_GT(std::abs(plain.depth_m[1] - 6.0), 1.0);
  PixelPaths restarted = Start({2.03, 20.0});
  ASSERT_TRUE(PolishPaths(plan, x, {}, &restarted).ok());
  EXPECT_NEAR(restarted.depth_m[0], 2.0, 1e-6);
  EXPECT_NEAR(restarted.depth_m[1], 6.0, 1e-6);
}

PhasorVector WithNoise(std::mt19937_64& rng, double variance, PhasorVector x) {
  if (variance == 0.0) return x;
  std::normal_distribution<double> gauss(0.0, std::sqrt(variance / 2.0));
  for (int l = 0; l < x.size(); ++l) x(l) += Complex(gauss(rng), gauss(rng));
  return x;
}

bool Identical(const PixelPaths& a, const PixelPaths& b) {
  return a.count == b.count && a.depth_m == b.depth_m &&
         a.amplitude == b.amplitude && a.residual == b.residual;
}

TEST(PathPolishTest, RestartsAreSkippedWhenTheResidualIsWhite) {
  // A good start on high-SNR data (50 and 60 dB, P = 1..3): the first
  // descent is the ML fit, its residual is the noise with no significant
  // periodogram peak, and the gated polishing is the plain descent bit for
  // bit. (Noise-free data is no such case: its residual is the descent's
  // leftover model error, coherent, and a restart may refine it by
  // rounding-level amounts.)
  const FrequencyPlan plan = FrequencyPlan::Default();
  const std::vector<std::vector<double>> depth_sets{
      {6.2}, {1.0, 4.0}, {1.0, 4.0, 7.0}, {2.5, 9.0, 21.0}};
  const std::vector<double> amp_values{1.0, 0.25, 1.0 / 16};
  PolishOptions plain;
  plain.residual_restarts = 0;
  std::mt19937_64 rng(31);
  for (const auto& depths : depth_sets) {
    std::vector<Complex> amps(amp_values.begin(),
                              amp_values.begin() + depths.size());
    const PhasorVector clean = Model(plan, depths, amps);
    for (double variance : {1e-5, 1e-6}) {  // 50, 60 dB
      for (int trial = 0; trial < 20; ++trial) {
        const PhasorVector x = WithNoise(rng, variance, clean);
        std::vector<double> start = depths;
        for (std::size_t k = 0; k < start.size(); ++k) {
          start[k] += (k % 2 ? -0.02 : 0.03);
        }
        PixelPaths gated = Start(start);
        PixelPaths descent = Start(start);
        ASSERT_TRUE(PolishPaths(plan, x, {}, &gated).ok());
        ASSERT_TRUE(PolishPaths(plan, x, plain, &descent).ok());
        EXPECT_TRUE(Identical(gated, descent))
            << depths.size() << " paths, variance " << variance << ", trial "
            << trial;
      }
    }
  }
}

TEST(PathPolishTest, GateSkipsRestartsThatOnlyFitNoise) {
  // One path in 30 dB noise fitted with two: the spare path fits noise. An
  // ungated restart moves it to the residual's (noise) peak and usually
  // finds a lower cost; the gate sees a white residual and keeps the
  // descent's answer in all but the few pixels where noise alone crosses
  // the threshold (about 2 %).
  const FrequencyPlan plan = FrequencyPlan::Default();
  const PhasorVector clean = Model(plan, {5.0}, {1.0});
  PolishOptions plain;
  plain.residual_restarts = 0;
  PolishOptions ungated;
  ungated.restart_coherence = 0.0;
  std::mt19937_64 rng(32);
  constexpr int kTrials = 200;
  int gated_as_plain = 0;
  int ungated_as_plain = 0;
  for (int t = 0; t < kTrials; ++t) {
    const PhasorVector x = WithNoise(rng, 1e-3, clean);
    PixelPaths gated = Start({5.01, 15.0});
    PixelPaths descent = gated;
    PixelPaths always = gated;
    ASSERT_TRUE(PolishPaths(plan, x, {}, &gated).ok());
    ASSERT_TRUE(PolishPaths(plan, x, plain, &descent).ok());
    ASSERT_TRUE(PolishPaths(plan, x, ungated, &always).ok());
    gated_as_plain += Identical(gated, descent) ? 1 : 0;
    ungated_as_plain += Identical(always, descent) ? 1 : 0;
  }
  std::printf("gated = descent in %d / %d, ungated = descent in %d / %d\n",
              gated_as_plain,
              kTrials,
              ungated_as_plain,
              kTrials);
  EXPECT_GE(gated_as_plain, 0.9 * kTrials);
  EXPECT_LE(ungated_as_plain, 0.7 * kTrials);
}

TEST(PathPolishTest, GateKeepsTheRestartForAMisplacedWeakPath) {
  // As ResidualRestartRecoversAMisplacedWeakPath, in 30 and 40 dB noise
  // (relative to the strong path): the missed weak path leaves a coherent
  // residual peak far above the threshold, so the restart still runs and
  // finds it, with the default gate as without it.
  const FrequencyPlan plan = FrequencyPlan::Default();
  const PhasorVector clean = Model(plan, {2.0, 6.0}, {1.0, 0.25});
  PolishOptions plain;
  plain.residual_restarts = 0;
  PolishOptions ungated;
  ungated.restart_coherence = 0.0;
  std::mt19937_64 rng(33);
  for (double variance : {1e-3, 1e-4}) {
    for (int t = 0; t < 20; ++t) {
      const PhasorVector x = WithNoise(rng, variance, clean);
      PixelPaths descent = Start({2.03, 20.0});
      PixelPaths gated = descent;
      PixelPaths always = descent;
      ASSERT_TRUE(PolishPaths(plan, x, plain, &descent).ok());
      ASSERT_TRUE(PolishPaths(plan, x, {}, &gated).ok());
      ASSERT_TRUE(PolishPaths(plan, x, ungated, &always).ok());
      EXPECT_GT(std::abs(descent.depth_m[1] - 6.0), 1.0);
      EXPECT_NEAR(gated.depth_m[0], 2.0, 0.02) << variance << " " << t;
      EXPECT_NEAR(gated.depth_m[1], 6.0, 0.1) << variance << " " << t;
      EXPECT_TRUE(Identical(gated, always)) << variance << " " << t;
    }
  }
}

TEST(PathPolishTest, GateOpensOnShortPlansToo) {
  // N = 8: the residual peak can reach at most N ||r||^2 = 8 ||r||^2, so a
  // gate at a fixed 8 ||r||^2 would never open. The coherence gate (a share
  // of N ||r||^2) opens for the coherent residual a misplaced weak path
  // leaves, and the restart recovers it as without the gate.
  auto plan = FrequencyPlan::FirstHarmonics(8);
  ASSERT_TRUE(plan.ok());
  const PhasorVector clean = Model(*plan, {2.0, 14.0}, {1.0, 0.3});
  PolishOptions plain;
  plain.residual_restarts = 0;
  PolishOptions ungated;
  ungated.restart_coherence = 0.0;
  std::mt19937_64 rng(34);
  for (int t = 0; t < 20; ++t) {
    const PhasorVector x = WithNoise(rng, 1e-4, clean);
    PixelPaths descent = Start({2.03, 30.0});
    PixelPaths gated = descent;
    PixelPaths always = descent;
    ASSERT_TRUE(PolishPaths(*plan, x, plain, &descent).ok());
    ASSERT_TRUE(PolishPaths(*plan, x, {}, &gated).ok());
    ASSERT_TRUE(PolishPaths(*plan, x, ungated, &always).ok());
    EXPECT_GT(std::abs(descent.depth_m[1] - 14.0), 1.0) << t;
    EXPECT_NEAR(gated.depth_m[0], 2.0, 0.05) << t;
    EXPECT_NEAR(gated.depth_m[1], 14.0, 0.2) << t;
    EXPECT_TRUE(Identical(gated, always)) << t;
  }
}

TEST(PathPolishTest, WrapsDepthsIntoTheUnambiguousRange) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const double range = plan.unambiguous_range_m();
  // A target at 3 cm seen by a start on the other side of the wrap.
  const PhasorVector x = Model(plan, {0.03}, {1.0});
  PixelPaths paths = Start({range - 0.02});
  ASSERT_TRUE(PolishPaths(plan, x, {}, &paths).ok());
  EXPECT_NEAR(paths.depth_m[0], 0.03, 1e-6);
  // And one just below the top of the range, started past it.
  const PhasorVector y = Model(plan, {range - 0.01}, {1.0});
  paths = Start({range + 0.03});
  ASSERT_TRUE(PolishPaths(plan, y, {}, &paths).ok());
  EXPECT_NEAR(paths.depth_m[0], range - 0.01, 1e-6);
  EXPECT_LT(paths.depth_m[0], range);
}

TEST(PathPolishTest, ResultIsSortedByDepth) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const PhasorVector x = Model(plan, {3.0, 8.0}, {0.3, 1.0});
  PixelPaths paths = Start({3.05, 7.9});
  ASSERT_TRUE(PolishPaths(plan, x, {}, &paths).ok());
  EXPECT_NEAR(paths.depth_m[0], 3.0, 1e-6);
  EXPECT_NEAR(paths.amplitude[0], 0.3, 1e-6);
  EXPECT_NEAR(paths.depth_m[1], 8.0, 1e-6);
  EXPECT_NEAR(paths.amplitude[1], 1.0, 1e-6);
}

TEST(PathPolishTest, ComplexModelFitsUncalibratedPhases) {
  // Each path carries its own phase (an uncalibrated IRF): the real model
  // cannot fit it, the complex one recovers the depths exactly.
  const FrequencyPlan plan = FrequencyPlan::Default();
  const std::vector<double> depths{2.0, 6.5};
  const PhasorVector x =
      Model(plan, depths, {std::polar(1.0, 0.7), std::polar(0.4, -2.0)});
  PolishOptions complex_options;
  complex_options.amplitude_model = AmplitudeModel::kComplex;
  PixelPaths paths = Start({2.04, 6.45});
  ASSERT_TRUE(PolishPaths(plan, x, complex_options, &paths).ok());
  EXPECT_NEAR(paths.depth_m[0], 2.0, 1e-6);
  EXPECT_NEAR(paths.depth_m[1], 6.5, 1e-6);
  EXPECT_NEAR(paths.amplitude[0], 1.0, 1e-6);
  EXPECT_NEAR(paths.amplitude[1], 0.4, 1e-6);
  EXPECT_LT(paths.residual, 1e-6);

  PixelPaths real_paths = Start({2.04, 6.45});
  ASSERT_TRUE(PolishPaths(plan, x, {}, &real_paths).ok());
  EXPECT_GT(real_paths.residual == -1.0 ? 1.0 : real_paths.residual, 0.05);
}

TEST(PathPolishTest, WorksOnOtherPlansIncludingTheDynamicKernel) {
  // Eight harmonics with step 2 (range 18.7 m), and five paths (dynamic size).
  auto plan = FrequencyPlan::Create(4e6, {2, 4, 6, 8, 10, 12, 14, 16});
  ASSERT_TRUE(plan.ok());
  const PhasorVector x = Model(*plan, {1.5, 7.0}, {1.0, 0.5});
  PixelPaths paths = Start({1.53, 6.97});
  ASSERT_TRUE(PolishPaths(*plan, x, {}, &paths).ok());
  EXPECT_NEAR(paths.depth_m[0], 1.5, 1e-6);
  EXPECT_NEAR(paths.depth_m[1], 7.0, 1e-6);

  const FrequencyPlan full = FrequencyPlan::Default();
  const std::vector<double> five{1.0, 5.0, 10.0, 16.0, 25.0};
  const PhasorVector y = Model(full, five, {1.0, 0.8, 0.6, 0.5, 0.4});
  std::vector<double> start = five;
  for (double& d : start) d += 0.02;
  PixelPaths many = Start(start);
  ASSERT_TRUE(PolishPaths(full, y, {}, &many).ok());
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(many.depth_m[k], five[k], 1e-6);
}

TEST(PathPolishTest, ReducesErrorUnderNoiseOnAverage) {
  // Started from the truth plus 3 cm, noisy data (SNR 30 dB): the polished
  // depth is the ML estimate, within a few CRLB of the truth.
  const FrequencyPlan plan = FrequencyPlan::Default();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double sigma2 = 1e-3;
  const double bound = SinglePathDepthBound(plan, 1.0, sigma2);
  double se = 0.0;
  const int trials = 200;
  for (int t = 0; t < trials; ++t) {
    PhasorVector x = Model(plan, {9.0}, {1.0});
    for (int l = 0; l < plan.size(); ++l) {
      x(l) += std::sqrt(sigma2 / 2) * Complex(gauss(rng), gauss(rng));
    }
    PixelPaths paths = Start({9.03});
    ASSERT_TRUE(PolishPaths(plan, x, {}, &paths).ok());
    se += std::pow(paths.depth_m[0] - 9.0, 2);
  }
  const double rmse = std::sqrt(se / trials);
  EXPECT_LT(rmse, 1.3 * bound);
  EXPECT_GT(rmse, 0.7 * bound);
}

// Three paths with light noise, for a fit of two: the weak third one the
// model leaves out makes the residual large.
PhasorVector ThreePathsForATwoPathFit(const FrequencyPlan& plan,
                                      std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  return WithNoise(rng, 1e-3, Model(plan, {3.0, 5.5, 8.2}, {1.0, 0.5, 0.15}));
}

// A descent run to its end: no restarts, no statistical stopping rule.
PolishOptions DescentToTheEnd() {
  PolishOptions o;
  o.max_iterations = 200;
  o.residual_restarts = 0;
  o.depth_tolerance_sigma = 0.0;
  return o;
}

// The fits of x from {3.15, 5.3} m with `converged` and with `early`.
struct TwoFits {
  PixelPaths converged;
  PixelPaths early;
};
TwoFits PolishBoth(const FrequencyPlan& plan,
                   const PhasorVector& x,
                   const PolishOptions& converged,
                   const PolishOptions& early) {
  TwoFits fits{Start({3.15, 5.3}), Start({3.15, 5.3})};
  EXPECT_TRUE(PolishPaths(plan, x, converged, &fits.converged).ok());
  EXPECT_TRUE(PolishPaths(plan, x, early, &fits.early).ok());
  return fits;
}

// depth_tolerance_sigma ends the descent within a small share of the
// depth's standard error, before depth_tolerance_m would where the
// residual is large; the answer must still be the fully converged one to
// within 1 % of its Cramer-Rao bound at the noise level the residual shows.
TEST(PathPolishTest, StatisticalToleranceStopsWithinAShareOfTheStandardError) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const PhasorVector x = ThreePathsForATwoPathFit(plan, 20261213);
  const PolishOptions converged = DescentToTheEnd();
  PolishOptions statistical = converged;
  statistical.depth_tolerance_sigma = 0.01;

  const auto [full, early] = PolishBoth(plan, x, converged, statistical);
  ASSERT_EQ(full.count, 2);
  ASSERT_EQ(early.count, 2);
  ASSERT_LT(std::abs(full.depth_m[0] - 3.0), 0.05);
  ASSERT_LT(std::abs(full.depth_m[1] - 5.5), 0.05);

  // The residual's noise level: E|n|^2 = cost / (N - P) (2N - 2P real
  // degrees of freedom, half the complex variance each).
  const double cost = std::pow(full.residual * x.norm(), 2);
  const double noise_variance = cost / (plan.size() - 2);
  const auto bound = DepthCramerRaoBound(plan,
                                         {full.depth_m.data(), 2},
                                         {full.amplitude.data(), 2},
                                         noise_variance);
  ASSERT_TRUE(bound.ok()) << bound.status().message();
  bool stopped_early = false;
  for (int q = 0; q < 2; ++q) {
    const double moved = std::abs(early.depth_m[q] - full.depth_m[q]);
    EXPECT_LE(moved, 0.01 * (*bound)[q]) << "path " << q;
    stopped_early |= moved > 0.0;
  }
  EXPECT_TRUE(stopped_early)
      << "the statistical rule never ended the descent before 1e-7 m did";
}

// With an unmodelled third path the residual is large, where Gauss-Newton
// (J^T J alone) converges only linearly; with the residual's curvature
// (VarProKernel::Curvature) the descent is Newton's and converges
// quadratically. From 15 cm and 20 cm off, the larger of the two depths'
// distances to the converged answer after 1..4 steps: Newton 4.7e-2,
// 8.8e-4, 7.0e-7, 2.0e-12 m; Gauss-Newton 1.6e-2, 1.7e-3, 1.9e-4, 2.0e-5 m.
TEST(PathPolishTest, ConvergesQuadraticallyWhereTheResidualIsLarge) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const PhasorVector x = ThreePathsForATwoPathFit(plan, 20261218);
  PolishOptions converged = DescentToTheEnd();
  converged.depth_tolerance_m = 0.0;
  PolishOptions four_steps = converged;
  four_steps.max_iterations = 4;

  const auto [full, early] = PolishBoth(plan, x, converged, four_steps);
  ASSERT_EQ(early.count, 2);
  ASSERT_GT(full.residual, 0.05) << "the residual must be large for the test";
  for (int q = 0; q < 2; ++q) {
    std::printf("path %d: %.3g m from the converged depth after 4 steps\n",
                q,
                std::abs(early.depth_m[q] - full.depth_m[q]));
    EXPECT_LT(std::abs(early.depth_m[q] - full.depth_m[q]), 1e-9)
        << "path " << q;
  }
}

TEST(PathPolishTest, RejectsMalformedInput) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const PhasorVector x = Model(plan, {4.0}, {1.0});
  PixelPaths paths = Start({4.0});
  EXPECT_FALSE(PolishPaths(plan, x, {}, nullptr).ok());
  EXPECT_FALSE(PolishPaths(plan, x.head(8), {}, &paths).ok());
  PhasorVector bad = x;
  bad(3) = Complex(NAN, 0.0);
  EXPECT_FALSE(PolishPaths(plan, bad, {}, &paths).ok());
  PolishOptions options;
  options.max_iterations = 0;
  EXPECT_FALSE(PolishPaths(plan, x, options, &paths).ok());
  options = {};
  options.depth_tolerance_m = -1.0;
  EXPECT_FALSE(PolishPaths(plan, x, options, &paths).ok());
  options = {};
  options.depth_tolerance_sigma = -0.01;
  EXPECT_FALSE(ValidatePolishOptions(options).ok());
  options.depth_tolerance_sigma = NAN;
  EXPECT_FALSE(PolishPaths(plan, x, options, &paths).ok());
  options.depth_tolerance_sigma = 0.0;  // off
  EXPECT_TRUE(ValidatePolishOptions(options).ok());
  options = {};
  options.residual_restarts = -1;
  EXPECT_FALSE(ValidatePolishOptions(options).ok());
  options = {};
  options.initial_damping = NAN;
  EXPECT_FALSE(ValidatePolishOptions(options).ok());
  options = {};
  options.restart_coherence = -1.0;
  EXPECT_FALSE(ValidatePolishOptions(options).ok());
  options.restart_coherence = NAN;
  EXPECT_FALSE(PolishPaths(plan, x, options, &paths).ok());
  options.restart_coherence = INFINITY;
  EXPECT_FALSE(ValidatePolishOptions(options).ok());
  options.restart_coherence = 1.0;  // a share of the energy: never exceeded
  EXPECT_FALSE(ValidatePolishOptions(options).ok());
  options.restart_coherence = 0.0;  // always restart
  EXPECT_TRUE(ValidatePolishOptions(options).ok());
  PixelPaths nan_start = Start({NAN});
  EXPECT_FALSE(PolishPaths(plan, x, {}, &nan_start).ok());
  PixelPaths negative = Start({1.0});
  negative.count = -1;
  EXPECT_FALSE(PolishPaths(plan, x, {}, &negative).ok());
  // Two frequencies identify at most two real-amplitude paths.
  auto small = FrequencyPlan::FirstHarmonics(2);
  ASSERT_TRUE(small.ok());
  PixelPaths three = Start({1.0, 5.0, 9.0});
  auto status = PolishPaths(*small, Model(*small, {1.0}, {1.0}), {}, &three);
  EXPECT_EQ(status.code(), StatusCode::kOutOfRange);
  // No paths: nothing to do, not an error.
  PixelPaths none;
  EXPECT_TRUE(PolishPaths(plan, x, {}, &none).ok());
  EXPECT_EQ(none.count, 0);
}

}  // namespace
}  // namespace tof
