// One typed suite that every estimator passes (the shared contract), and a
// second one for the estimators that resolve more than one path.

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "support/phasor_model.h"
#include "tof/baseline_estimator.h"
#include "tof/idft_estimator.h"
#include "tof/matrix_pencil.h"

namespace tof {
namespace {

using testing::DepthError;
using testing::IdealPhasors;
using testing::Path;

// Each trait: how to build the estimator, and the noise-free single-path
// depth tolerance it guarantees.
struct BaselineTraits {
  static std::unique_ptr<Estimator> Make(const FrequencyPlan& plan) {
    return std::move(*MakeBaselineEstimator(plan));
  }
  static double SinglePathTolerance(const FrequencyPlan&) { return 1e-6; }
};

struct IdftTraits {
  static constexpr double kLambda = 100.0;
  static std::unique_ptr<Estimator> Make(const FrequencyPlan& plan) {
    return std::move(*MakeIdftEstimator(plan, {.lambda = kLambda}));
  }
  // Half a grid step: the peak is the nearest grid point.
  static double SinglePathTolerance(const FrequencyPlan& plan) {
    return 0.5 * plan.unambiguous_range_m() / (kLambda * plan.size()) + 1e-9;
  }
};

struct MatrixPencilTraits {
  static std::unique_ptr<Estimator> Make(const FrequencyPlan& plan) {
    return std::move(*MakeMatrixPencilEstimator(plan));
  }
  static double SinglePathTolerance(const FrequencyPlan&) { return 1e-6; }
};

template <typename Traits>
class EstimatorContract : public ::testing::Test {
 protected:
  FrequencyPlan plan_ = FrequencyPlan::Default();
  std::unique_ptr<Estimator> estimator_ = Traits::Make(plan_);
};

using AllEstimators =
    ::testing::Types<BaselineTraits, IdftTraits, MatrixPencilTraits>;
TYPED_TEST_SUITE(EstimatorContract, AllEstimators);

TYPED_TEST(EstimatorContract, RecoversOnePathAnywhereInRange) {
  const double range = this->plan_.unambiguous_range_m();
  const double tolerance = TypeParam::SinglePathTolerance(this->plan_);
  // 0 m, close to 0, the Fig. 6 case, and just below the wrap-around.
  std::vector<double> depths = {0.0, 0.013, 11.4, range - 0.02};
  for (int i = 0; i < 40; ++i) depths.push_back(range * (i + 0.37) / 40.0);
  for (double d : depths) {
    PixelPaths out;
    ASSERT_TRUE(this->estimator_
                    ->Estimate(IdealPhasors(this->plan_, {{d, 0.8}}), 1, &out)
                    .ok());
    ASSERT_EQ(out.count, 1) << d;
    EXPECT_LE(DepthError(out.depth_m[0], d, range), tolerance) << "depth " << d;
    EXPECT_GE(out.depth_m[0], 0.0);
    EXPECT_LT(out.depth_m[0], range);
    EXPECT_NEAR(out.amplitude[0], 0.8, 1e-3) << d;
    EXPECT_LT(out.residual, 1e-2) << d;
  }
}

TYPED_TEST(EstimatorContract, WorksWithFewerFrequencies) {
  for (int n : {2, 4, 8}) {
    const FrequencyPlan plan = *FrequencyPlan::FirstHarmonics(n);
    auto estimator = TypeParam::Make(plan);
    PixelPaths out;
    ASSERT_TRUE(
        estimator->Estimate(IdealPhasors(plan, {{17.3, 1.0}}), 1, &out).ok());
    EXPECT_LE(DepthError(out.depth_m[0], 17.3, plan.unambiguous_range_m()),
              TypeParam::SinglePathTolerance(plan))
        << n << " frequencies";
  }
}

TYPED_TEST(EstimatorContract, RejectsWrongSize) {
  PixelPaths out;
  const PhasorVector x = PhasorVector::Ones(15);
  const Status s = this->estimator_->Estimate(x, 1, &out);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("expected 16"), std::string::npos) << s.message();
}

TYPED_TEST(EstimatorContract, RejectsNonFiniteCoefficients) {
  PhasorVector x = IdealPhasors(this->plan_, {{5.0, 1.0}});
  x[3] = Complex(std::numeric_limits<double>::quiet_NaN(), 0);
  PixelPaths out;
  Status s = this->estimator_->Estimate(x, 1, &out);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("coefficient 3"), std::string::npos)
      << s.message();
  x[3] = Complex(0, std::numeric_limits<double>::infinity());
  EXPECT_FALSE(this->estimator_->Estimate(x, 1, &out).ok());
}

TYPED_TEST(EstimatorContract, RejectsPathCountsItCannotDeliver) {
  PixelPaths out;
  const PhasorVector x = IdealPhasors(this->plan_, {{5.0, 1.0}});
  EXPECT_EQ(this->estimator_->Estimate(x, 0, &out).code(),
            StatusCode::kInvalidArgument);
  const int too_many = this->estimator_->max_supported_paths() + 1;
  const Status s = this->estimator_->Estimate(x, too_many, &out);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("max_paths"), std::string::npos) << s.message();
}

TYPED_TEST(EstimatorContract, NoSignalGivesNoPath) {
  PixelPaths out;
  ASSERT_TRUE(this->estimator_->Estimate(PhasorVector::Zero(16), 1, &out).ok());
  EXPECT_EQ(out.count, 0);
}

// Estimators that separate several paths.
template <typename Traits>
class MultipathEstimator : public EstimatorContract<Traits> {};
using MultipathEstimators = ::testing::Types<IdftTraits, MatrixPencilTraits>;
TYPED_TEST_SUITE(MultipathEstimator, MultipathEstimators);

TYPED_TEST(MultipathEstimator, ReturnsPathsSortedByDepth) {
  PixelPaths out;
  ASSERT_TRUE(
      this->estimator_
          ->Estimate(
              IdealPhasors(this->plan_, {{20.0, 1.0}, {5.0, 0.7}}), 2, &out)
          .ok());
  ASSERT_EQ(out.count, 2);
  EXPECT_LT(out.depth_m[0], out.depth_m[1]);
}

TYPED_TEST(MultipathEstimator, Fig6TwoBounces) {
  // Paper Fig. 6 (right): targets at 3.25 m and 7.5 m.
  PixelPaths out;
  ASSERT_TRUE(
      this->estimator_
          ->Estimate(
              IdealPhasors(this->plan_, {{3.25, 1.0}, {7.5, 0.5}}), 2, &out)
          .ok());
  ASSERT_EQ(out.count, 2);
  // The IDFT's peaks are pulled by the other path's side lobes (its
  // resolution is c / (2 N f0) = 2.34 m); the pencil is exact.
  const bool exact = this->estimator_->name() == "matrix-pencil";
  EXPECT_NEAR(out.depth_m[0], 3.25, exact ? 1e-3 : 0.25);
  EXPECT_NEAR(out.depth_m[1], 7.5, exact ? 1e-3 : 0.75);
}

// The matrix pencil's exact-recovery promise: P = 1, 2, 3 paths, any
// separation >= 1 m (circular, so across the wrap-around too), < 1 mm error.
TEST(MatrixPencil, ExactRecoveryForUpToThreePathsAnywhere) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const double range = plan.unambiguous_range_m();
  auto pencil = std::move(*MakeMatrixPencilEstimator(plan));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> depth(0.0, range);
  std::uniform_real_distribution<double> amp(0.2, 1.0);
  int tested = 0;
  for (int p = 1; p <= 3; ++p) {
    for (int trial = 0; trial < 300; ++trial) {
      std::vector<Path> paths;
      while (static_cast<int>(paths.size()) < p) {
        const double d = depth(rng);
        bool ok = true;
        for (const Path& q : paths)
          ok &= DepthError(d, q.depth_m, range) >= 1.0;
        if (ok) paths.push_back({d, amp(rng)});
      }
      if (trial == 0) paths[0].depth_m = 0.01;          // near 0 m
      if (trial == 1) paths[0].depth_m = range - 0.01;  // near the wrap
      if (trial <= 1 && p > 1) {
        bool ok = true;
        for (int k = 1; k < p; ++k)
          ok &= DepthError(paths[0].depth_m, paths[k].depth_m, range) >= 1.0;
        if (!ok) continue;
      }
      PixelPaths out;
      ASSERT_TRUE(pencil->Estimate(IdealPhasors(plan, paths), p, &out).ok());
      ASSERT_EQ(out.count, p);
      std::sort(paths.begin(), paths.end(), [](const Path& a, const Path& b) {
        return a.depth_m < b.depth_m;
      });
      for (int k = 0; k < p; ++k) {
        // Match each truth path to the closest estimate (circularly).
        double best = range;
        for (int e = 0; e < p; ++e)
          best = std::min(best,
                          DepthError(out.depth_m[e], paths[k].depth_m, range));
        EXPECT_LT(best, 1e-3)
            << "P=" << p << " trial " << trial << " path " << k;
      }
      ++tested;
    }
  }
  EXPECT_GE(tested, 890);
}

TEST(MatrixPencil, ResolvesUpToEightPathsWithSixteenFrequencies) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  auto pencil = std::move(*MakeMatrixPencilEstimator(plan));
  EXPECT_GE(pencil->max_supported_paths(), 8);
  std::vector<Path> paths;
  for (int k = 0; k < 8; ++k) paths.push_back({1.0 + 4.5 * k, 1.0 - 0.1 * k});
  PixelPaths out;
  ASSERT_TRUE(pencil->Estimate(IdealPhasors(plan, paths), 8, &out).ok());
  ASSERT_EQ(out.count, 8);
  for (int k = 0; k < 8; ++k) {
    EXPECT_NEAR(out.depth_m[k], paths[k].depth_m, 1e-3);
    EXPECT_NEAR(out.amplitude[k], paths[k].amplitude, 1e-3);
  }
}

TEST(MatrixPencil, RejectsNonUniformPlan) {
  const FrequencyPlan plan = *FrequencyPlan::Create(4e6, {1, 2, 4, 8});
  auto pencil = MakeMatrixPencilEstimator(plan);
  ASSERT_FALSE(pencil.ok());
  EXPECT_NE(pencil.status().message().find("uniformly spaced"),
            std::string::npos);
}

TEST(MatrixPencil, EstimatesPathCountPerPixel) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  auto pencil = std::move(
      *MakeMatrixPencilEstimator(plan, {.estimate_path_count = true}));
  const std::vector<std::vector<Path>> pixels = {
      {{6.0, 1.0}},
      {{1.0, 1.0}, {6.0, 0.25}},
      {{1.0, 1.0}, {4.0, 0.25}, {9.0, 1.0 / 16}},
  };
  std::mt19937_64 rng(3);
  for (const auto& truth : pixels) {
    for (int trial = 0; trial < 50; ++trial) {
      PhasorVector x = IdealPhasors(plan, truth);
      testing::AddNoise(1e-3, rng, &x);  // 60 dB
      PixelPaths out;
      ASSERT_TRUE(pencil->Estimate(x, 4, &out).ok());
      EXPECT_EQ(out.count, static_cast<int>(truth.size()));
    }
  }
}

// The coarse-to-fine search finds exactly the full grid's peaks (the same
// grid points, so bit-identical depths): random
// scenes of 1-3 paths (>= 1 m apart, amplitudes 0.05-1), noise-free and at
// 10-40 dB, lambda 100 and 1000, 1 m and 0 m minimum separation.
TEST(Idft, CoarseToFineSearchEqualsTheFullGrid) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> depth(0.0, plan.unambiguous_range_m());
  std::uniform_real_distribution<double> amplitude(0.05, 1.0);
  for (double lambda : {100.0, 1000.0}) {
    for (double separation : {1.0, 0.0}) {
      const IdftOptions fast_options{.lambda = lambda,
                                     .min_separation_m = separation};
      IdftOptions full_options = fast_options;
      full_options.full_grid = true;
      auto fast = MakeIdftEstimator(plan, fast_options);
      auto full = MakeIdftEstimator(plan, full_options);
      ASSERT_TRUE(fast.ok() && full.ok());
      for (int t = 0; t < 150; ++t) {
        std::vector<testing::Path> paths;
        for (int k = 0; k <= t % 3; ++k)
          paths.push_back({depth(rng), amplitude(rng)});
        PhasorVector x = testing::IdealPhasors(plan, paths);
        if (t % 4 != 0)
          testing::AddNoise(std::pow(10.0, -(t % 4) * 10.0 / 20.0), rng, &x);
        PixelPaths a, b;
        ASSERT_TRUE((*fast)->Estimate(x, 3, &a).ok());
        ASSERT_TRUE((*full)->Estimate(x, 3, &b).ok());
        ASSERT_EQ(a.count, b.count) << "lambda " << lambda << " trial " << t;
        for (int k = 0; k < a.count; ++k) {
          EXPECT_EQ(a.depth_m[k], b.depth_m[k])
              << "trial " << t << " path " << k;
          // Same grid point; the magnitudes differ by summation order only.
          EXPECT_NEAR(a.amplitude[k], b.amplitude[k], 1e-12 * b.amplitude[k])
              << "trial " << t;
        }
        EXPECT_NEAR(a.residual, b.residual, 1e-12) << "trial " << t;
      }
    }
  }
}

TEST(Idft, RejectsBadOptions) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  EXPECT_FALSE(MakeIdftEstimator(plan, {.lambda = 0.5}).ok());
  EXPECT_FALSE(MakeIdftEstimator(plan, {.lambda = NAN}).ok());
  EXPECT_FALSE(MakeIdftEstimator(plan, {.min_separation_m = -1}).ok());
}

TEST(Baseline, IsBiasedByMultipathWhereThePencilIsNot) {
  // Why the product exists: the four-bucket phase mixes the paths.
  const FrequencyPlan plan = FrequencyPlan::Default();
  const PhasorVector x = IdealPhasors(plan, {{1.0, 1.0}, {6.0, 0.25}});
  PixelPaths base, mp;
  ASSERT_TRUE((*MakeBaselineEstimator(plan))->Estimate(x, 1, &base).ok());
  ASSERT_TRUE((*MakeMatrixPencilEstimator(plan))->Estimate(x, 2, &mp).ok());
  EXPECT_GT(std::abs(base.depth_m[0] - 1.0), 0.5);
  EXPECT_LT(std::abs(mp.depth_m[0] - 1.0), 1e-3);
}

// The residual of a one-path estimate is that of the least-squares fit of
// the path's amplitude at its depth (here by Householder QR): on a uniform
// plan (the closed form's power recurrence) and a non-uniform one.
TEST(Baseline, ResidualIsTheOnePathLeastSquaresResidual) {
  for (const FrequencyPlan& plan :
       {FrequencyPlan::Default(),
        *FrequencyPlan::Create(4e6, {1, 2, 4, 7, 11})}) {
    const PhasorVector x = IdealPhasors(plan, {{3.0, 1.0}, {9.5, 0.4}});
    PixelPaths out;
    ASSERT_TRUE((*MakeBaselineEstimator(plan))->Estimate(x, 1, &out).ok());
    ASSERT_EQ(out.count, 1);
    PhasorMatrix v(plan.size(), 1);
    const double t = DepthToDelay(out.depth_m[0]);
    for (int l = 0; l < plan.size(); ++l) {
      v(l, 0) = std::polar(1.0, -plan.angular_frequency(l) * t);
    }
    const PhasorVector a = v.colPivHouseholderQr().solve(x);
    const double expected = (x - v * a).norm() / x.norm();
    EXPECT_GT(expected, 0.05);  // the second path is left in the residual
    EXPECT_NEAR(out.residual, expected, 1e-12) << plan.size() << " frequencies";
  }
}

}  // namespace
}  // namespace tof
