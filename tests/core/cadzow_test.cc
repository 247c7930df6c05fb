#include "tof/cadzow.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "support/phasor_model.h"
#include "tof/idft_estimator.h"
#include "tof/matrix_pencil.h"

namespace tof {
namespace {

TEST(Cadzow, LeavesAnExactLowRankSignalUnchanged) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const PhasorVector clean =
      testing::IdealPhasors(plan, {{2.0, 1.0}, {9.0, 0.4}});
  PhasorVector x = clean;
  CadzowDenoise({.iterations = 15, .rank = 2}, x);
  EXPECT_TRUE(testing::VectorsNear(x, clean, 2e-2));
}

// The warm-started rank-P iteration gives the reference's answer (full
// eigendecomposition every iteration): noisy scenes of 1-3 paths, ranks
// 1-3 (also above the scene's path count: clustered noise eigenvalues),
// 10-40 dB per coefficient.
TEST(Cadzow, MatchesTheFullEigendecompositionReference) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> depth(1.0, 30.0);
  std::uniform_real_distribution<double> amplitude(0.2, 1.0);
  double worst = 0;
  for (int t = 0; t < 120; ++t) {
    const int paths = 1 + t % 3;
    const int rank = 1 + (t / 3) % 3;
    std::vector<testing::Path> spec;
    for (int k = 0; k < paths; ++k)
      spec.push_back({depth(rng), amplitude(rng)});
    PhasorVector x = testing::IdealPhasors(plan, spec);
    testing::AddNoise(std::pow(10.0, -(10.0 + 10.0 * (t % 4)) / 20.0), rng, &x);
    PhasorVector fast = x;
    PhasorVector reference = x;
    CadzowDenoise({.iterations = 15, .rank = rank}, fast);
    CadzowDenoiseReference({.iterations = 15, .rank = rank}, reference);
    const double error = (fast - reference).norm() / reference.norm();
    worst = std::max(worst, error);
    EXPECT_LT(error, 1e-8) << "trial " << t << ": " << paths << " paths, rank "
                           << rank;
  }
  std::printf("worst relative difference %.2e\n", worst);
}

TEST(Cadzow, NoiseDropsOnTheCoefficientsAndTheDepths) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  auto pencil = std::move(*MakeMatrixPencilEstimator(plan));
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> depth(1.0, 30.0);
  double noisy_err = 0, denoised_err = 0, noisy_depth = 0, denoised_depth = 0;
  const int trials = 300;
  for (int t = 0; t < trials; ++t) {
    const double d = depth(rng);
    const PhasorVector clean = testing::IdealPhasors(plan, {{d, 1.0}});
    PhasorVector x = clean;
    testing::AddNoise(0.3, rng, &x);  // 10.5 dB per coefficient
    PhasorVector y = x;
    CadzowDenoise({.iterations = 15, .rank = 1}, y);
    noisy_err += (x - clean).squaredNorm();
    denoised_err += (y - clean).squaredNorm();
    PixelPaths a, b;
    ASSERT_TRUE(pencil->Estimate(x, 1, &a).ok());
    ASSERT_TRUE(pencil->Estimate(y, 1, &b).ok());
    noisy_depth += std::pow(testing::DepthError(a.depth_m[0], d, 37.47), 2);
    denoised_depth += std::pow(testing::DepthError(b.depth_m[0], d, 37.47), 2);
  }
  EXPECT_LT(denoised_err, 0.5 * noisy_err)
      << "coefficient error " << noisy_err << " -> " << denoised_err;
  EXPECT_LT(denoised_depth, noisy_depth)
      << "depth RMSE " << std::sqrt(noisy_depth / trials) << " -> "
      << std::sqrt(denoised_depth / trials);
}

TEST(Cadzow, ValidatesPlanAndOptions) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  EXPECT_TRUE(ValidateCadzow(plan, {15, 3}).ok());
  EXPECT_FALSE(ValidateCadzow(plan, {0, 3}).ok());
  EXPECT_FALSE(ValidateCadzow(plan, {15, 0}).ok());
  EXPECT_FALSE(ValidateCadzow(plan, {15, 17}).ok());
  // X_{-L..L} is not complete for l = 2..5.
  EXPECT_FALSE(
      ValidateCadzow(*FrequencyPlan::Create(4e6, {2, 3, 4, 5}), {15, 1}).ok());
  EXPECT_TRUE(
      ValidateCadzow(*FrequencyPlan::Create(4e6, {2, 4, 6, 8}), {15, 1}).ok());
}

}  // namespace
}  // namespace tof
