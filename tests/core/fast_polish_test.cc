// Equivalence of the batched polishing (tof/fast_polish.h) with the
// reference PolishPaths (tof/path_polish.h) on the same inputs, all started
// from the reference matrix pencil, fixed seeds. Tolerances:
//  - noise-free data: depths within 1e-6 m of the truth;
//  - noisy data (30 and 40 dB, P = 1, 2, 3): depth RMSE against the truth
//    within 5 % of PolishPaths' per path, and per pixel every depth within
//    kSameDepthM of PolishPaths' in >= 95 % of pixels;
//  - the contract (start kept exactly, non-negative amplitudes, wrapped and
//    sorted depths), the errors of PolishPaths, and the reference's answer
//    bit for bit where PolishBatch delegates (complex amplitudes, P > 3,
//    non-uniform plans);
//  - the same with the restarts' coherence gate off
//    (restart_coherence = 0), and the gate's decision per lane;
//  - the Cramer-Rao check of tests/accuracy/crlb_efficiency_test.cc:
//    polished RMSE within 1.1x the bound.
// Every test runs once per kernel instruction set this CPU supports.

#include "tof/fast_polish.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "support/random_scene.h"
#include "tof/crlb.h"
#include "tof/matrix_pencil.h"
#include "tof/path_polish.h"
#include "tof/units.h"

namespace tof {
namespace {

// Two polishings "agree" on a pixel when every depth is this close.
constexpr double kSameDepthM = 1e-6;

using testing::RandomScene;
using testing::Synthesize;
using Scene = testing::RandomPaths;

void AddNoise(std::mt19937_64& rng, double variance, PhasorVector* x) {
  std::normal_distribution<double> noise(0.0, std::sqrt(variance / 2.0));
  for (int l = 0; l < x->size(); ++l)
    (*x)[l] += Complex(noise(rng), noise(rng));
}

double CircularError(double a, double b, double range) {
  const double d = std::fmod(std::abs(a - b), range);
  return std::min(d, range - d);
}

bool SameDepths(const PixelPaths& a, const PixelPaths& b, double tolerance) {
  if (a.count != b.count) return false;
  for (int k = 0; k < a.count; ++k) {
    if (!(std::abs(a.depth_m[k] - b.depth_m[k]) <= tolerance)) return false;
  }
  return true;
}

bool Identical(const PixelPaths& a, const PixelPaths& b) {
  return a.count == b.count && a.depth_m == b.depth_m &&
         a.amplitude == b.amplitude && a.residual == b.residual;
}

// A batch of pixels with their pencil starts and the truth.
struct Problem {
  PhasorMatrix x;
  std::vector<PixelPaths> start;
  std::vector<Scene> truth;
};

Problem MakeProblem(const FrequencyPlan& plan,
                    int paths,
                    int pixels,
                    double snr_db,  // +inf: noise-free
                    unsigned seed,
                    double depth_span_m = 0) {  // 0: the plan's range
  std::mt19937_64 rng(seed);
  auto pencil = MakeMatrixPencilEstimator(plan);
  EXPECT_TRUE(pencil.ok());
  Problem problem;
  problem.x.resize(plan.size(), pixels);
  for (int i = 0; i < pixels; ++i) {
    Scene scene = RandomScene(
        rng,
        paths,
        depth_span_m > 0 ? depth_span_m : plan.unambiguous_range_m(),
        1.5,
        /*fixed_amplitudes=*/i % 2 == 0);
    PhasorVector x = Synthesize(plan, scene);
    if (std::isfinite(snr_db)) {
      auto variance = NoiseVarianceForSnr(snr_db, scene.amplitude);
      EXPECT_TRUE(variance.ok());
      AddNoise(rng, *variance, &x);
    }
    PixelPaths start;
    EXPECT_TRUE((*pencil)->Estimate(x, paths, &start).ok());
    problem.x.col(i) = x;
    problem.start.push_back(start);
    problem.truth.push_back(scene);
  }
  return problem;
}

std::vector<PixelPaths> Reference(const FrequencyPlan& plan,
                                  const Problem& problem,
                                  const PolishOptions& options) {
  std::vector<PixelPaths> out = problem.start;
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_TRUE(PolishPaths(plan, problem.x.col(i), options, &out[i]).ok());
  }
  return out;
}

// Per path (depth order), the RMSE against the truth.
std::vector<double> DepthRmse(const std::vector<PixelPaths>& paths,
                              const std::vector<Scene>& truth,
                              double range) {
  const int p = static_cast<int>(truth[0].depth_m.size());
  std::vector<double> sum(p, 0.0);
  for (std::size_t i = 0; i < paths.size(); ++i) {
    for (int k = 0; k < p; ++k) {
      const double e =
          CircularError(paths[i].depth_m[k], truth[i].depth_m[k], range);
      sum[k] += e * e;
    }
  }
  for (double& s : sum) s = std::sqrt(s / paths.size());
  return sum;
}

void ExpectContract(const FrequencyPlan& plan,
                    const std::vector<PixelPaths>& paths) {
  const double range = plan.unambiguous_range_m();
  for (const PixelPaths& p : paths) {
    for (int k = 0; k < p.count; ++k) {
      EXPECT_GE(p.amplitude[k], 0.0);
      EXPECT_GE(p.depth_m[k], 0.0);
      EXPECT_LT(p.depth_m[k], range);
      if (k > 0) {
        EXPECT_LE(p.depth_m[k - 1], p.depth_m[k]);
      }
    }
    EXPECT_GE(p.residual, 0.0);
  }
}

class FastPolishTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    setenv("TOF_FAST_MP_ISA", GetParam().c_str(), 1);
    if (PolishBatchKernelIsa() != GetParam()) {
      unsetenv("TOF_FAST_MP_ISA");
      GTEST_SKIP() << "CPU lacks " << GetParam();
    }
  }
  void TearDown() override { unsetenv("TOF_FAST_MP_ISA"); }
};

TEST_P(FastPolishTest, NoiseFreeDepthsAreExact) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const double range = plan.unambiguous_range_m();
  for (int p = 1; p <= 3; ++p) {
    Problem problem = MakeProblem(plan, p, 64, INFINITY, 100 + p);
    // Perturb the starts so there is something to polish.
    for (PixelPaths& s : problem.start) {
      for (int k = 0; k < p; ++k) s.depth_m[k] += 0.01 * (k + 1);
    }
    std::vector<PixelPaths> out = problem.start;
    ASSERT_TRUE(PolishBatch(plan, problem.x, {}, out).ok());
    double worst = 0;
    for (std::size_t i = 0; i < out.size(); ++i) {
      ASSERT_EQ(out[i].count, p);
      for (int k = 0; k < p; ++k) {
        worst = std::max(
            worst,
            CircularError(
                out[i].depth_m[k], problem.truth[i].depth_m[k], range));
      }
      EXPECT_LT(out[i].residual, 1e-6);
    }
    std::printf("P=%d noise-free: worst depth error %.3g m\n", p, worst);
    EXPECT_LT(worst, 1e-6) << "P=" << p;
    ExpectContract(plan, out);
  }
}

// Noisy data against PolishPaths on `plan`.
void CompareNoisy(const FrequencyPlan& plan,
                  int pixels,
                  unsigned seed,
                  double depth_span_m = 0,
                  const PolishOptions& options = {},
                  double residual_gap_tolerance = 1e-9) {
  const double range = plan.unambiguous_range_m();
  for (int p = 1; p <= 3; ++p) {
    for (double snr : {30.0, 40.0}) {
      const Problem problem = MakeProblem(plan,
                                          p,
                                          pixels,
                                          snr,
                                          seed + 10 * p + static_cast<int>(snr),
                                          depth_span_m);
      const std::vector<PixelPaths> reference =
          Reference(plan, problem, options);
      std::vector<PixelPaths> fast = problem.start;
      ASSERT_TRUE(PolishBatch(plan, problem.x, options, fast).ok());
      ExpectContract(plan, fast);
      int same = 0;
      double residual_gap = 0;
      for (int i = 0; i < pixels; ++i) {
        if (SameDepths(fast[i], reference[i], kSameDepthM)) {
          ++same;
          residual_gap = std::max(
              residual_gap, std::abs(fast[i].residual - reference[i].residual));
        }
      }
      const double agree = static_cast<double>(same) / pixels;
      const std::vector<double> rmse_ref =
          DepthRmse(reference, problem.truth, range);
      const std::vector<double> rmse_fast =
          DepthRmse(fast, problem.truth, range);
      for (int k = 0; k < p; ++k) {
        std::printf(
            "P=%d SNR=%2.0f dB path %d: RMSE ref %.4f mm, batch "
            "%.4f mm (%.4f)\n",
            p,
            snr,
            k + 1,
            1e3 * rmse_ref[k],
            1e3 * rmse_fast[k],
            rmse_fast[k] / rmse_ref[k]);
        EXPECT_LE(rmse_fast[k], 1.05 * rmse_ref[k])
            << "P=" << p << " SNR " << snr << " path " << k + 1;
      }
      std::printf(
          "P=%d SNR=%2.0f dB: %.2f %% of pixels within %.0e m, "
          "residual gap %.2g\n",
          p,
          snr,
          100 * agree,
          kSameDepthM,
          residual_gap);
      EXPECT_GE(agree, 0.95) << "P=" << p << " SNR " << snr;
      EXPECT_LT(residual_gap, residual_gap_tolerance);
    }
  }
}

TEST_P(FastPolishTest, NoisyMatchesReference) {
  CompareNoisy(FrequencyPlan::Default(), 800, 7);
}

// Without the restarts' coherence gate (every round runs, the
// behaviour before PolishOptions::restart_coherence).
TEST_P(FastPolishTest, NoisyMatchesReferenceWithoutRestartGate) {
  PolishOptions options;
  options.restart_coherence = 0.0;
  CompareNoisy(FrequencyPlan::Default(), 400, 9, 0, options);
}

// The gate per lane, mixed in every batch: even pixels fit one path in
// 30 dB noise with two (white residual: the gate skips the restarts), odd
// pixels have a weak path started 14 m off (coherent residual peak: the
// restart runs and recovers it). Each pixel is PolishPaths' answer.
TEST_P(FastPolishTest, RestartGatePerLaneAsReference) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  std::mt19937_64 rng(51);
  constexpr int kPixels = 64;
  PhasorMatrix x(plan.size(), kPixels);
  std::vector<PixelPaths> start(kPixels);
  for (int i = 0; i < kPixels; ++i) {
    const bool misplaced = i % 2 == 1;
    Scene scene =
        misplaced ? Scene{{2.0, 6.0}, {1.0, 0.25}} : Scene{{5.0}, {1.0}};
    PhasorVector col = Synthesize(plan, scene);
    AddNoise(rng, 1e-3, &col);
    x.col(i) = col;
    start[i].count = 2;
    start[i].depth_m[0] = misplaced ? 2.03 : 5.01;
    start[i].depth_m[1] = misplaced ? 20.0 : 15.0;
  }
  std::vector<PixelPaths> out = start;
  ASSERT_TRUE(PolishBatch(plan, x, {}, out).ok());
  int same = 0;
  for (int i = 0; i < kPixels; ++i) {
    PixelPaths ref = start[i];
    ASSERT_TRUE(PolishPaths(plan, x.col(i), {}, &ref).ok());
    same += SameDepths(out[i], ref, kSameDepthM) ? 1 : 0;
    if (i % 2 == 1) {
      EXPECT_NEAR(out[i].depth_m[0], 2.0, 0.02) << i;
      EXPECT_NEAR(out[i].depth_m[1], 6.0, 0.1) << i;
    }
  }
  EXPECT_GE(same, kPixels - 1);
  ExpectContract(plan, out);
}

// Step 2 with odd harmonics (gcd 1): the periodogram's twiddle stride. The
// pencil identifies depths modulo half the range (its shift period), so the
// scenes stay in the first half.
TEST_P(FastPolishTest, NoisyMatchesReferenceOnOddHarmonics) {
  auto plan = FrequencyPlan::Create(4e6, {1, 3, 5, 7, 9, 11, 13, 15, 17, 19});
  ASSERT_TRUE(plan.ok());
  CompareNoisy(*plan, 150, 11, plan->unambiguous_range_m() / 2);
}

// The same with N = 8, a power of two: the periodogram by FFT, with the
// twiddle stride. Three paths in eight coefficients often stop at the
// iteration limit with a non-zero gradient, where depths equal to 1e-6 m
// leave residuals up to ~3e-9 apart (the direct periodogram gives the same
// gap), so the residual tolerance is 1e-8 here.
TEST_P(FastPolishTest, NoisyMatchesReferenceOnOddHarmonicsByFft) {
  auto plan = FrequencyPlan::Create(4e6, {1, 3, 5, 7, 9, 11, 13, 15});
  ASSERT_TRUE(plan.ok());
  CompareNoisy(*plan, 150, 13, plan->unambiguous_range_m() / 2, {}, 1e-8);
}

TEST_P(FastPolishTest, KeepsStartsThatCannotBeImproved) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  Scene scene{{3.0, 9.0}, {1.0, 0.5}};
  PhasorMatrix x(plan.size(), 3);
  x.col(0) = Synthesize(plan, scene);
  x.col(1).setZero();  // no signal
  x.col(2) = Synthesize(plan, scene);
  std::vector<PixelPaths> start(3);
  for (PixelPaths& s : start) {
    s.count = 2;
    s.depth_m[0] = 5.0;
    s.depth_m[1] = 5.0;  // coincident: dependent columns
    s.amplitude[0] = 0.123;
    s.amplitude[1] = 0.456;
    s.residual = 0.789;
  }
  start[1].depth_m[1] = 6.0;
  start[2].count = 0;  // nothing to polish
  std::vector<PixelPaths> out = start;
  ASSERT_TRUE(PolishBatch(plan, x, {}, out).ok());
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(Identical(out[i], start[i])) << i;
}

TEST_P(FastPolishTest, ErrorsAsPolishPaths) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  Problem problem = MakeProblem(plan, 2, 12, 40.0, 5);
  auto expect_same = [&](const PhasorMatrix& x,
                         const PolishOptions& options,
                         std::vector<PixelPaths> paths,
                         int bad_pixel,
                         bool options_error = false) {
    const std::vector<PixelPaths> before = paths;
    const Status batch = PolishBatch(plan, x, options, paths);
    EXPECT_FALSE(batch.ok());
    for (std::size_t i = 0; i < paths.size(); ++i) {
      EXPECT_TRUE(Identical(paths[i], before[i])) << "changed pixel " << i;
    }
    if (bad_pixel >= 0) {
      PixelPaths one = before[bad_pixel];
      const Status ref = PolishPaths(plan, x.col(bad_pixel), options, &one);
      EXPECT_EQ(batch.code(), ref.code()) << batch.ToString();
      EXPECT_NE(batch.message().find(ref.message()), std::string::npos)
          << batch.ToString();
      if (!options_error) {
        EXPECT_NE(batch.message().find("pixel " + std::to_string(bad_pixel)),
                  std::string::npos);
      }
    }
  };
  PolishOptions bad_options;
  bad_options.max_iterations = 0;
  expect_same(problem.x, bad_options, problem.start, 0, true);
  bad_options = {};
  bad_options.initial_damping = -1;
  expect_same(problem.x, bad_options, problem.start, 0, true);
  bad_options = {};
  bad_options.restart_coherence = -1;
  expect_same(problem.x, bad_options, problem.start, 0, true);
  bad_options.restart_coherence = std::numeric_limits<double>::infinity();
  expect_same(problem.x, bad_options, problem.start, 0, true);

  PhasorMatrix nan = problem.x;
  nan(3, 7) = Complex(std::numeric_limits<double>::quiet_NaN(), 0.0);
  expect_same(nan, {}, problem.start, 7);
  std::vector<PixelPaths> zero_count = problem.start;
  zero_count[7].count = 0;  // PolishPaths checks x before the count
  expect_same(nan, {}, zero_count, 7);

  std::vector<PixelPaths> too_many = problem.start;
  too_many[4].count = kMaxPaths + 1;
  expect_same(problem.x, {}, too_many, 4);
  too_many[4].count = 11;  // complex amplitudes: 3 * 11 > 2 * 16
  PolishOptions complex_options;
  complex_options.amplitude_model = AmplitudeModel::kComplex;
  expect_same(problem.x, complex_options, too_many, 4);
  std::vector<PixelPaths> infinite = problem.start;
  infinite[9].depth_m[1] = std::numeric_limits<double>::infinity();
  expect_same(problem.x, {}, infinite, 9);

  // Size mismatches.
  expect_same(problem.x.topRows(15), {}, problem.start, -1);
  std::vector<PixelPaths> fewer(problem.start.begin(), problem.start.end() - 1);
  expect_same(problem.x, {}, fewer, -1);
  EXPECT_EQ(PolishBatch(plan, problem.x.topRows(15), {}, problem.start).code(),
            StatusCode::kInvalidArgument);
}

// Where PolishBatch delegates, it is PolishPaths bit for bit.
TEST_P(FastPolishTest, DelegatedCasesAreTheReference) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  PolishOptions complex_options;
  complex_options.amplitude_model = AmplitudeModel::kComplex;
  {
    const Problem problem = MakeProblem(plan, 2, 20, 35.0, 21);
    const std::vector<PixelPaths> ref =
        Reference(plan, problem, complex_options);
    std::vector<PixelPaths> out = problem.start;
    ASSERT_TRUE(PolishBatch(plan, problem.x, complex_options, out).ok());
    for (int i = 0; i < 20; ++i) EXPECT_TRUE(Identical(out[i], ref[i])) << i;
  }
  {
    const Problem problem = MakeProblem(plan, 4, 10, 40.0, 22);  // P > 3
    const std::vector<PixelPaths> ref = Reference(plan, problem, {});
    std::vector<PixelPaths> out = problem.start;
    ASSERT_TRUE(PolishBatch(plan, problem.x, {}, out).ok());
    for (int i = 0; i < 10; ++i) EXPECT_TRUE(Identical(out[i], ref[i])) << i;
  }
  {
    auto sparse = FrequencyPlan::Create(4e6, {1, 2, 4, 5, 7, 8, 10});
    ASSERT_TRUE(sparse.ok());
    std::mt19937_64 rng(23);
    PhasorMatrix x(sparse->size(), 10);
    std::vector<PixelPaths> start(10);
    for (int i = 0; i < 10; ++i) {
      Scene scene =
          RandomScene(rng, 2, sparse->unambiguous_range_m(), 3.0, false);
      PhasorVector col = Synthesize(*sparse, scene);
      AddNoise(rng, 1e-4, &col);
      x.col(i) = col;
      start[i].count = 2;
      start[i].depth_m[0] = scene.depth_m[0] + 0.05;
      start[i].depth_m[1] = scene.depth_m[1] - 0.05;
    }
    std::vector<PixelPaths> ref = start;
    for (int i = 0; i < 10; ++i) {
      ASSERT_TRUE(PolishPaths(*sparse, x.col(i), {}, &ref[i]).ok());
    }
    std::vector<PixelPaths> out = start;
    ASSERT_TRUE(PolishBatch(*sparse, x, {}, out).ok());
    for (int i = 0; i < 10; ++i) EXPECT_TRUE(Identical(out[i], ref[i])) << i;
  }
}

// Mixed path counts in one call (separate batches per P), restarts off.
TEST_P(FastPolishTest, MixedPathCountsWithoutRestarts) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  PolishOptions options;
  options.residual_restarts = 0;
  std::vector<Problem> parts;
  for (int p = 1; p <= 3; ++p)
    parts.push_back(MakeProblem(plan, p, 13, 35.0, 40 + p));
  PhasorMatrix x(plan.size(), 39);
  std::vector<PixelPaths> start;
  for (int i = 0; i < 13; ++i) {
    for (int p = 0; p < 3; ++p) {
      x.col(static_cast<int>(start.size())) = parts[p].x.col(i);
      start.push_back(parts[p].start[i]);
    }
  }
  std::vector<PixelPaths> out = start;
  ASSERT_TRUE(PolishBatch(plan, x, options, out).ok());
  int same = 0;
  for (int i = 0; i < 39; ++i) {
    PixelPaths ref = start[i];
    ASSERT_TRUE(PolishPaths(plan, x.col(i), options, &ref).ok());
    same += SameDepths(out[i], ref, kSameDepthM) ? 1 : 0;
  }
  EXPECT_GE(same, 37);
}

// tests/accuracy/crlb_efficiency_test.cc for PolishBatch: the same ideal
// model, amplitudes (1, 1/4, 1/16), geometry (first depth in [0.5, 10) m,
// separations 2-8 m), SNR 30 and 40 dB; RMSE <= 1.1x the bound.
TEST_P(FastPolishTest, ReachesTheCramerRaoBound) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  auto pencil = MakeMatrixPencilEstimator(plan);
  ASSERT_TRUE(pencil.ok());
  constexpr int kTrials = 1000;
  const std::vector<double> amplitudes = {1.0, 0.25, 1.0 / 16};
  for (int p = 1; p <= 3; ++p) {
    for (double snr : {30.0, 40.0}) {
      std::mt19937_64 rng(20261213 + 1000 * p + static_cast<int>(snr * 10));
      std::uniform_real_distribution<double> first(0.5, 10.0);
      std::uniform_real_distribution<double> separation(2.0, 8.0);
      const std::span<const double> amps(amplitudes.data(), p);
      const double variance = *NoiseVarianceForSnr(snr, amps);
      PhasorMatrix x(plan.size(), kTrials);
      std::vector<PixelPaths> paths(kTrials);
      std::vector<std::vector<double>> truth(kTrials);
      std::vector<double> bound2(p, 0.0);
      for (int t = 0; t < kTrials; ++t) {
        Scene scene;
        scene.depth_m.push_back(first(rng));
        for (int k = 1; k < p; ++k) {
          scene.depth_m.push_back(scene.depth_m.back() + separation(rng));
        }
        scene.amplitude.assign(amps.begin(), amps.end());
        PhasorVector col = Synthesize(plan, scene);
        AddNoise(rng, variance, &col);
        x.col(t) = col;
        auto bound =
            DepthCramerRaoBound(plan, scene.depth_m, scene.amplitude, variance);
        ASSERT_TRUE(bound.ok());
        for (int k = 0; k < p; ++k) bound2[k] += (*bound)[k] * (*bound)[k];
        ASSERT_TRUE((*pencil)->Estimate(col, p, &paths[t]).ok());
        truth[t] = scene.depth_m;
      }
      ASSERT_TRUE(PolishBatch(plan, x, {}, paths).ok());
      for (int k = 0; k < p; ++k) {
        // Nearest polished path to the true one (paths >= 2 m apart).
        double sum2 = 0;
        for (int t = 0; t < kTrials; ++t) {
          double e = std::numeric_limits<double>::infinity();
          for (int j = 0; j < paths[t].count; ++j) {
            e = std::min(e,
                         CircularError(paths[t].depth_m[j],
                                       truth[t][k],
                                       plan.unambiguous_range_m()));
          }
          sum2 += e * e;
        }
        const double ratio = std::sqrt(sum2 / bound2[k]);
        std::printf("P=%d SNR=%2.0f dB path %d: CRLB %.3f mm, batch %.3fx\n",
                    p,
                    snr,
                    k + 1,
                    1e3 * std::sqrt(bound2[k] / kTrials),
                    ratio);
        EXPECT_LE(ratio, 1.1) << "P=" << p << " SNR " << snr << " path " << k;
        EXPECT_GE(ratio, 0.9) << "P=" << p << " SNR " << snr << " path " << k;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Isa,
                         FastPolishTest,
                         ::testing::Values("generic", "avx2", "avx512"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace tof
