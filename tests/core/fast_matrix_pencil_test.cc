// Equivalence of the fast matrix pencil (tof/fast_matrix_pencil.h) with the
// reference implementation (tof/matrix_pencil.h) on the same inputs.
// Tolerances: noise-free depths within 1e-6 m of the reference (and of the
// truth), amplitudes and residuals within 1e-6 (relative / absolute);
// noisy data: depth RMSE within 5 % of the reference's over 1500 trials per
// path count with a fixed seed. Every test runs once per kernel instruction
// set this CPU supports.

#include "tof/fast_matrix_pencil.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "support/random_scene.h"
#include "tof/matrix_pencil.h"
#include "tof/units.h"

namespace tof {
namespace {

using testing::RandomScene;
using testing::Synthesize;
using Scene = testing::RandomPaths;

// The scene's coefficients plus complex white noise, each part drawn from
// `noise`.
PhasorVector NoisyCoefficients(const FrequencyPlan& plan,
                               const Scene& scene,
                               std::mt19937_64& rng,
                               std::normal_distribution<double>& noise) {
  PhasorVector v = Synthesize(plan, scene);
  for (int l = 0; l < plan.size(); ++l) v[l] += Complex(noise(rng), noise(rng));
  return v;
}

// Distance on the depth circle [0, range).
double CircularError(double a, double b, double range) {
  const double d = std::fmod(std::abs(a - b), range);
  return std::min(d, range - d);
}

// Fast estimator with the kernel capped at `isa` (skips if the CPU lacks it).
class FastMatrixPencilTest : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<FastMatrixPencilEstimator> MakeFast(
      const FrequencyPlan& plan, const MatrixPencilOptions& options = {}) {
    setenv("TOF_FAST_MP_ISA", GetParam().c_str(), 1);
    auto fast = MakeFastMatrixPencilEstimator(plan, options);
    unsetenv("TOF_FAST_MP_ISA");
    EXPECT_TRUE(fast.ok()) << fast.status().ToString();
    return std::move(*fast);
  }
  std::unique_ptr<Estimator> MakeReference(
      const FrequencyPlan& plan, const MatrixPencilOptions& options = {}) {
    auto ref = MakeMatrixPencilEstimator(plan, options);
    EXPECT_TRUE(ref.ok()) << ref.status().ToString();
    return std::move(*ref);
  }
  // True when the requested kernel is what runs (else the test is moot).
  bool KernelAvailable(const FastMatrixPencilEstimator& fast) {
    return fast.kernel_isa() == GetParam();
  }
};

TEST_P(FastMatrixPencilTest, NoiseFreeMatchesReferenceAndTruth) {
  std::mt19937_64 rng(20261213);
  for (int n : {4, 8, 16}) {
    const FrequencyPlan plan = *FrequencyPlan::FirstHarmonics(n);
    auto fast = MakeFast(plan);
    if (!KernelAvailable(*fast))
      GTEST_SKIP() << GetParam() << " not on this CPU";
    auto ref = MakeReference(plan);
    const double range = plan.unambiguous_range_m();
    for (int p = 1; p <= std::min(3, fast->max_supported_paths()); ++p) {
      // Fewer frequencies resolve less: keep paths apart accordingly.
      const double separation = range / (n / 2.0 + 1.0);
      for (int trial = 0; trial < 40; ++trial) {
        const Scene scene = RandomScene(rng, p, range, separation);
        const PhasorVector x = Synthesize(plan, scene);
        PixelPaths f;
        PixelPaths r;
        ASSERT_TRUE(fast->Estimate(x, p, &f).ok());
        ASSERT_TRUE(ref->Estimate(x, p, &r).ok());
        ASSERT_EQ(f.count, p);
        ASSERT_EQ(r.count, p);
        for (int k = 0; k < p; ++k) {
          EXPECT_LT(CircularError(f.depth_m[k], r.depth_m[k], range), 1e-6)
              << "N=" << n << " P=" << p << " path " << k;
          EXPECT_LT(CircularError(f.depth_m[k], scene.depth_m[k], range), 1e-6)
              << "N=" << n << " P=" << p << " path " << k;
          EXPECT_NEAR(f.amplitude[k], r.amplitude[k], 1e-6 * r.amplitude[k]);
          EXPECT_NEAR(f.amplitude[k], scene.amplitude[k], 1e-6);
        }
        EXPECT_NEAR(f.residual, r.residual, 1e-6);
        EXPECT_LT(f.residual, 1e-6);
      }
    }
  }
}

TEST_P(FastMatrixPencilTest, NoisyDepthRmseWithinFivePercentOfReference) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  auto fast = MakeFast(plan);
  if (!KernelAvailable(*fast)) GTEST_SKIP() << GetParam() << " not on this CPU";
  auto ref = MakeReference(plan);
  const double range = plan.unambiguous_range_m();
  std::mt19937_64 rng(42);
  constexpr int kTrials = 1500;
  // Per-coefficient complex noise: 2 % of a unit path (about 34 dB SNR for
  // the strongest path, down to 24 dB for the weakest).
  std::normal_distribution<double> noise(0.0, 0.02 / std::sqrt(2.0));
  for (int p = 1; p <= 3; ++p) {
    double ref_se = 0;
    double fast_se = 0;
    double fast_ref_max = 0;
    PhasorMatrix batch(plan.size(), kTrials);
    std::vector<Scene> scenes;
    for (int trial = 0; trial < kTrials; ++trial) {
      scenes.push_back(RandomScene(rng, p, range, 4.0));
      batch.col(trial) = NoisyCoefficients(plan, scenes.back(), rng, noise);
    }
    std::vector<PixelPaths> fast_out(kTrials);
    const FastMatrixPencilStats before = fast->stats();
    ASSERT_TRUE(fast->EstimateBatch(batch, p, fast_out).ok());
    // The kernel itself solved (almost) every pixel.
    EXPECT_LT(fast->stats().reference_pixels - before.reference_pixels,
              kTrials / 100u)
        << "P=" << p;
    for (int trial = 0; trial < kTrials; ++trial) {
      PixelPaths r;
      ASSERT_TRUE(ref->Estimate(batch.col(trial), p, &r).ok());
      ASSERT_EQ(fast_out[trial].count, p);
      for (int k = 0; k < p; ++k) {
        const double truth = scenes[trial].depth_m[k];
        ref_se += std::pow(CircularError(r.depth_m[k], truth, range), 2);
        fast_se += std::pow(
            CircularError(fast_out[trial].depth_m[k], truth, range), 2);
        fast_ref_max = std::max(
            fast_ref_max,
            CircularError(fast_out[trial].depth_m[k], r.depth_m[k], range));
      }
    }
    const double ref_rmse = std::sqrt(ref_se / (kTrials * p));
    const double fast_rmse = std::sqrt(fast_se / (kTrials * p));
    EXPECT_NEAR(fast_rmse / ref_rmse, 1.0, 0.05)
        << "P=" << p << " fast " << fast_rmse << " m, reference " << ref_rmse
        << " m";
    // Same estimator: pixel by pixel the two agree far inside the noise.
    EXPECT_LT(fast_ref_max, 0.05 * ref_rmse + 1e-6) << "P=" << p;
  }
}

// More paths asked for than the scene has (the common case): the extra
// dimensions are noise with clustered eigenvalues, where the subspace
// iteration does not converge in its budget and the kernel hands over to an
// exact Jacobi eigensolver, i.e. the same subspace as the reference's SVD.
// Where two noise eigenvalues nearly coincide the noise directions are ill
// defined for both, so: the real (strongest) path within 1e-6 m and the
// residual within 1e-6 in every pixel, all three paths in >= 95 % of pixels,
// and the real path's depth RMSE within 5 % of the reference's.
TEST_P(FastMatrixPencilTest, OnePathSceneAskedForThreeMatchesReference) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  auto fast = MakeFast(plan);
  if (!KernelAvailable(*fast)) GTEST_SKIP() << GetParam() << " not on this CPU";
  auto ref = MakeReference(plan);
  const double range = plan.unambiguous_range_m();
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.02 / std::sqrt(2.0));
  constexpr int kPixels = 400;
  PhasorMatrix x(plan.size(), kPixels);
  std::vector<double> truth(kPixels);
  for (int i = 0; i < kPixels; ++i) {
    const Scene scene = RandomScene(rng, 1, range, 1.0);
    truth[i] = scene.depth_m[0];
    x.col(i) = NoisyCoefficients(plan, scene, rng, noise);
  }
  std::vector<PixelPaths> out(kPixels);
  ASSERT_TRUE(fast->EstimateBatch(x, 3, out).ok());
  double fast_se = 0;
  double ref_se = 0;
  int all_paths_agree = 0;
  for (int i = 0; i < kPixels; ++i) {
    PixelPaths r;
    ASSERT_TRUE(ref->Estimate(x.col(i), 3, &r).ok());
    ASSERT_EQ(out[i].count, 3);
    // The strongest path (the real one) always agrees.
    const int fs =
        static_cast<int>(std::max_element(out[i].amplitude.begin(),
                                          out[i].amplitude.begin() + 3) -
                         out[i].amplitude.begin());
    const int rs = static_cast<int>(
        std::max_element(r.amplitude.begin(), r.amplitude.begin() + 3) -
        r.amplitude.begin());
    EXPECT_LT(CircularError(out[i].depth_m[fs], r.depth_m[rs], range), 1e-6);
    EXPECT_NEAR(out[i].residual, r.residual, 1e-6);
    bool agree = true;
    for (int k = 0; k < 3; ++k) {
      agree =
          agree && CircularError(out[i].depth_m[k], r.depth_m[k], range) < 1e-6;
    }
    all_paths_agree += agree;
    fast_se += std::pow(CircularError(out[i].depth_m[fs], truth[i], range), 2);
    ref_se += std::pow(CircularError(r.depth_m[rs], truth[i], range), 2);
  }
  EXPECT_NEAR(std::sqrt(fast_se / ref_se), 1.0, 0.05);
  EXPECT_GE(all_paths_agree, kPixels * 95 / 100);
  const FastMatrixPencilStats stats = fast->stats();
  EXPECT_EQ(stats.pixels, static_cast<std::uint64_t>(kPixels));
  EXPECT_GT(stats.exact_eigensolver_batches, 0u);
  EXPECT_LT(stats.reference_pixels, kPixels / 20u);
}

// The extra kernel passes (pixels left unconverged, pixels with fewer paths)
// are gathered across the whole call: with one one-path pixel in every
// 8-pixel stretch of a 3-path frame, fixed P = 3, the exact eigensolver runs
// on about one batch per 8 such pixels, not once per stretch; and the
// results still match pixel-by-pixel calls, which solve each pixel alone
// (depths within 1e-5 m: a batch iterates until its slowest lane converged,
// so the iterate a lane ends with depends on its batch mates).
TEST_P(FastMatrixPencilTest, ExtraPassesAreGatheredAcrossTheCall) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  auto fast = MakeFast(plan);
  auto single = MakeFast(plan);
  if (!KernelAvailable(*fast)) GTEST_SKIP() << GetParam() << " not on this CPU";
  const double range = plan.unambiguous_range_m();
  std::mt19937_64 rng(77);
  std::normal_distribution<double> noise(0.0, 0.01);
  constexpr int kPixels = 803;  // not a multiple of 8
  PhasorMatrix x(plan.size(), kPixels);
  int one_path = 0;
  for (int i = 0; i < kPixels; ++i) {
    const bool single_path = i % 8 == 3;
    one_path += single_path;
    x.col(i) = NoisyCoefficients(
        plan, RandomScene(rng, single_path ? 1 : 3, range, 2.0), rng, noise);
  }
  std::vector<PixelPaths> out(kPixels);
  ASSERT_TRUE(fast->EstimateBatch(x, 3, out).ok());
  const FastMatrixPencilStats stats = fast->stats();
  // Old behaviour: one exact batch per 8-pixel stretch (about 100 here).
  EXPECT_LE(stats.exact_eigensolver_batches,
            static_cast<std::uint64_t>(kPixels - one_path) / 8 / 4 +
                one_path / 8 + 2);
  for (int i = 0; i < kPixels; ++i) {
    PixelPaths one;
    ASSERT_TRUE(single->Estimate(x.col(i), 3, &one).ok());
    ASSERT_EQ(out[i].count, one.count) << i;
    for (int k = 0; k < one.count; ++k) {
      EXPECT_LT(CircularError(out[i].depth_m[k], one.depth_m[k], range), 1e-5)
          << "pixel " << i << " path " << k;
    }
    EXPECT_NEAR(out[i].residual, one.residual, 1e-6) << i;
  }
}

// Automatic path count: scenes of 1, 2 or 3 paths (amplitudes 0.3-1, so
// every path is above the 5 % rule), max_paths 3. Same count as the
// reference in >= 99 % of pixels; where the counts agree, the nearest
// path's depth within 1e-6 m whenever the count equals the truth.
// With the count estimated, pixels re-solved with fewer paths reuse the
// counting call's Gram matrix and iterate when the Hankel has at most
// kFastMpMaxKeptGramColumns columns, and start afresh otherwise; the
// sensor's plan (N = 16, L = 8) runs its own compiled instance of the
// kernel, other shapes the generic one. Every combination must agree with
// the reference.
TEST_P(FastMatrixPencilTest, EstimatedPathCountMatchesReference) {
  struct Case {
    int coefficients;
    int pencil;  // 0: the default L = N / 2
    const char* what;
  };
  for (const Case& c :
       {Case{16, 0, "sensor plan, kept Gram"},
        Case{16, 10, "generic instance, kept Gram"},
        Case{32, 24, "generic instance, Hankel too wide to keep"}}) {
    SCOPED_TRACE(c.what);
    StatusOr<FrequencyPlan> made =
        FrequencyPlan::FirstHarmonics(c.coefficients);
    ASSERT_TRUE(made.ok());
    const FrequencyPlan& plan = *made;
    const MatrixPencilOptions options{c.pencil, true, 0.05};
    auto fast = MakeFast(plan, options);
    if (!KernelAvailable(*fast))
      GTEST_SKIP() << GetParam() << " not on this CPU";
    auto ref = MakeReference(plan, options);
    const double range = plan.unambiguous_range_m();
    std::mt19937_64 rng(8);
    std::normal_distribution<double> noise(0.0, 0.01 / std::sqrt(2.0));
    constexpr int kPixels = 600;
    PhasorMatrix x(plan.size(), kPixels);
    std::vector<int> truth(kPixels);
    for (int i = 0; i < kPixels; ++i) {
      truth[i] = 1 + i % 3;
      x.col(i) = NoisyCoefficients(
          plan, RandomScene(rng, truth[i], range, 5.0), rng, noise);
    }
    std::vector<PixelPaths> out(kPixels);
    ASSERT_TRUE(fast->EstimateBatch(x, 3, out).ok());
    int same_count = 0;
    for (int i = 0; i < kPixels; ++i) {
      PixelPaths r;
      ASSERT_TRUE(ref->Estimate(x.col(i), 3, &r).ok());
      PixelPaths single;
      ASSERT_TRUE(fast->Estimate(x.col(i), 3, &single).ok());
      EXPECT_EQ(single.count, out[i].count) << "pixel " << i;
      if (out[i].count != r.count) continue;
      ++same_count;
      if (r.count != truth[i]) continue;
      for (int k = 0; k < r.count; ++k) {
        EXPECT_LT(CircularError(out[i].depth_m[k], r.depth_m[k], range), 1e-6)
            << "pixel " << i << " path " << k;
      }
      EXPECT_NEAR(out[i].residual, r.residual, 1e-6) << "pixel " << i;
    }
    EXPECT_GE(same_count, kPixels * 99 / 100);
    EXPECT_LT(fast->stats().reference_pixels, kPixels / 20u);
  }
}

TEST_P(FastMatrixPencilTest, BatchEqualsSinglePixelCalls) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  auto fast = MakeFast(plan);
  if (!KernelAvailable(*fast)) GTEST_SKIP() << GetParam() << " not on this CPU";
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  // 21 pixels: two full batches and a partial one.
  PhasorMatrix x(plan.size(), 21);
  for (int i = 0; i < x.cols(); ++i) {
    x.col(i) =
        NoisyCoefficients(plan, RandomScene(rng, 2, 37.0, 4.0), rng, noise);
  }
  std::vector<PixelPaths> batch(x.cols());
  ASSERT_TRUE(fast->EstimateBatch(x, 2, batch).ok());
  for (int i = 0; i < x.cols(); ++i) {
    PixelPaths single;
    ASSERT_TRUE(fast->Estimate(x.col(i), 2, &single).ok());
    ASSERT_EQ(single.count, batch[i].count);
    for (int k = 0; k < single.count; ++k) {
      EXPECT_NEAR(single.depth_m[k], batch[i].depth_m[k], 1e-9);
      EXPECT_NEAR(single.amplitude[k], batch[i].amplitude[k], 1e-9);
    }
    EXPECT_NEAR(single.residual, batch[i].residual, 1e-9);
  }
}

TEST_P(FastMatrixPencilTest, TransformedBatchEqualsBatchOfProduct) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  auto fast = MakeFast(plan);
  if (!KernelAvailable(*fast)) GTEST_SKIP() << GetParam() << " not on this CPU";
  std::mt19937_64 rng(17);
  std::normal_distribution<double> g(0.0, 1.0);
  // A compensation-like matrix: identity plus a 5 % perturbation.
  PhasorMatrix c = PhasorMatrix::Identity(16, 16);
  for (int i = 0; i < 16; ++i) {
    for (int j = 0; j < 16; ++j) c(i, j) += 0.05 * Complex(g(rng), g(rng));
  }
  PhasorMatrix x(16, 37);
  for (int i = 0; i < x.cols(); ++i) {
    x.col(i) = Synthesize(plan, RandomScene(rng, 2, 37.0, 4.0));
  }
  const PhasorMatrix cx = c * x;
  std::vector<PixelPaths> direct(x.cols());
  std::vector<PixelPaths> fused(x.cols());
  ASSERT_TRUE(fast->EstimateBatch(cx, 2, direct).ok());
  PhasorMatrix handed_back = PhasorMatrix::Zero(16, x.cols());
  ASSERT_TRUE(
      fast->EstimateBatchTransformed(c, x, 2, fused, handed_back.data()).ok());
  EXPECT_LT((handed_back - cx).norm(), 1e-12 * cx.norm());
  for (int i = 0; i < x.cols(); ++i) {
    ASSERT_EQ(direct[i].count, fused[i].count);
    for (int k = 0; k < direct[i].count; ++k) {
      EXPECT_NEAR(direct[i].depth_m[k], fused[i].depth_m[k], 1e-9);
      EXPECT_NEAR(direct[i].amplitude[k], fused[i].amplitude[k], 1e-9);
    }
    EXPECT_NEAR(direct[i].residual, fused[i].residual, 1e-9);
  }
  EXPECT_FALSE(
      fast->EstimateBatchTransformed(PhasorMatrix::Identity(8, 8), x, 2, fused)
          .ok());
}

TEST_P(FastMatrixPencilTest, DegeneratePixelsGetTheReferenceAnswer) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  auto fast = MakeFast(plan);
  if (!KernelAvailable(*fast)) GTEST_SKIP() << GetParam() << " not on this CPU";
  auto ref = MakeReference(plan);
  // No signal.
  PixelPaths f;
  PixelPaths r;
  const PhasorVector zero = PhasorVector::Zero(plan.size());
  ASSERT_TRUE(fast->Estimate(zero, 3, &f).ok());
  ASSERT_TRUE(ref->Estimate(zero, 3, &r).ok());
  EXPECT_EQ(f.count, r.count);
  EXPECT_EQ(f.residual, r.residual);
  // One noise-free path asked for as three: the signal subspace is rank
  // deficient; the fast path must give exactly the reference's answer.
  const PhasorVector one = Synthesize(plan, {{12.5}, {0.8}});
  ASSERT_TRUE(fast->Estimate(one, 3, &f).ok());
  ASSERT_TRUE(ref->Estimate(one, 3, &r).ok());
  ASSERT_EQ(f.count, r.count);
  for (int k = 0; k < r.count; ++k) {
    EXPECT_EQ(f.depth_m[k], r.depth_m[k]);
    EXPECT_EQ(f.amplitude[k], r.amplitude[k]);
  }
  // Two paths at the same depth are one path: same answer as the reference.
  const PhasorVector same = Synthesize(plan, {{7.0, 7.0}, {0.5, 0.5}});
  ASSERT_TRUE(fast->Estimate(same, 2, &f).ok());
  ASSERT_TRUE(ref->Estimate(same, 2, &r).ok());
  ASSERT_EQ(f.count, r.count);
  for (int k = 0; k < r.count; ++k) EXPECT_EQ(f.depth_m[k], r.depth_m[k]);
}

TEST_P(FastMatrixPencilTest, OutsideKernelScopeDelegatesToReference) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  std::mt19937_64 rng(3);
  const PhasorVector x = Synthesize(plan, RandomScene(rng, 4, 37.0, 5.0));
  // P = 4 (no closed-form roots) and automatic path count.
  for (const MatrixPencilOptions& options :
       {MatrixPencilOptions{}, MatrixPencilOptions{0, true, 0.05}}) {
    auto fast = MakeFast(plan, options);
    auto ref = MakeReference(plan, options);
    PixelPaths f;
    PixelPaths r;
    ASSERT_TRUE(fast->Estimate(x, 4, &f).ok());
    ASSERT_TRUE(ref->Estimate(x, 4, &r).ok());
    ASSERT_EQ(f.count, r.count);
    for (int k = 0; k < r.count; ++k) EXPECT_EQ(f.depth_m[k], r.depth_m[k]);
  }
}

TEST_P(FastMatrixPencilTest, ExplicitPencilParameterMatchesReference) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (int pencil : {3, 5, 7, 10, 12}) {
    const MatrixPencilOptions options{pencil, false, 0.05};
    auto fast = MakeFast(plan, options);
    if (!KernelAvailable(*fast))
      GTEST_SKIP() << GetParam() << " not on this CPU";
    auto ref = MakeReference(plan, options);
    for (int trial = 0; trial < 20; ++trial) {
      const PhasorVector x =
          NoisyCoefficients(plan, RandomScene(rng, 3, 37.0, 5.0), rng, noise);
      PixelPaths f;
      PixelPaths r;
      ASSERT_TRUE(fast->Estimate(x, 3, &f).ok());
      ASSERT_TRUE(ref->Estimate(x, 3, &r).ok());
      for (int k = 0; k < 3; ++k) {
        EXPECT_LT(CircularError(f.depth_m[k], r.depth_m[k], 37.47), 1e-4)
            << "L=" << pencil;
      }
      EXPECT_NEAR(f.residual, r.residual, 1e-6);
    }
  }
}

TEST_P(FastMatrixPencilTest, BadInputIsAnErrorNamingThePixel) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  auto fast = MakeFast(plan);
  PhasorMatrix x = PhasorMatrix::Ones(plan.size(), 12);
  x(5, 9) = Complex(std::nan(""), 0);
  std::vector<PixelPaths> out(12);
  Status s = fast->EstimateBatch(x, 1, out);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("pixel 9"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("coefficient 5"), std::string::npos)
      << s.message();

  std::vector<PixelPaths> short_out(3);
  EXPECT_FALSE(
      fast->EstimateBatch(PhasorMatrix::Ones(16, 4), 1, short_out).ok());
  EXPECT_FALSE(
      fast->EstimateBatch(PhasorMatrix::Ones(15, 3), 1, short_out).ok());
  EXPECT_FALSE(
      fast->EstimateBatch(PhasorMatrix::Ones(16, 3), 0, short_out).ok());
  EXPECT_FALSE(
      fast->EstimateBatch(PhasorMatrix::Ones(16, 3), 11, short_out).ok());
  PixelPaths paths;
  EXPECT_FALSE(fast->Estimate(PhasorVector::Ones(8), 1, &paths).ok());

  // Same factory errors as the reference.
  EXPECT_FALSE(
      MakeFastMatrixPencilEstimator(*FrequencyPlan::Create(4e6, {1, 2, 4, 8}))
          .ok());
  EXPECT_FALSE(MakeFastMatrixPencilEstimator(plan, {16, false, 0.05}).ok());
}

INSTANTIATE_TEST_SUITE_P(Isa,
                         FastMatrixPencilTest,
                         ::testing::Values("generic", "avx2", "avx512"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace tof
