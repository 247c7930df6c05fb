// Cramer-Rao bound: closed forms, scaling laws, and input validation.

#include "tof/crlb.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "tof/units.h"

namespace tof {
namespace {

constexpr double kSigma2 = 1e-3;

TEST(CrlbTest, OnePathMatchesClosedFormForBothAmplitudeModels) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  for (AmplitudeModel model :
       {AmplitudeModel::kReal, AmplitudeModel::kComplex}) {
    for (double depth : {0.0, 3.3, 20.0, 37.0}) {
      auto bound = DepthCramerRaoBound(plan,
                                       std::vector<double>{depth},
                                       std::vector<double>{0.7},
                                       kSigma2,
                                       model);
      ASSERT_TRUE(bound.ok()) << bound.status().ToString();
      ASSERT_EQ(bound->size(), 1u);
      EXPECT_NEAR((*bound)[0],
                  SinglePathDepthBound(plan, 0.7, kSigma2, model),
                  1e-9 * (*bound)[0]);
    }
  }
}

TEST(CrlbTest, SinglePathRealBoundHasTheExpectedValue) {
  // std(d) = (c/2) sigma / (a sqrt(2 sum w_l^2)), sum_{l=1..16} l^2 = 1496.
  const FrequencyPlan plan = FrequencyPlan::Default();
  const double w0 = kTwoPi * 4e6;
  const double expected = 0.5 * kSpeedOfLightMps * std::sqrt(kSigma2) /
                          std::sqrt(2.0 * 1496.0 * w0 * w0);
  EXPECT_NEAR(
      SinglePathDepthBound(plan, 1.0, kSigma2), expected, 1e-12 * expected);
  // Complex amplitudes cost sqrt(1496 / 340) in depth precision.
  EXPECT_NEAR(
      SinglePathDepthBound(plan, 1.0, kSigma2, AmplitudeModel::kComplex) /
          expected,
      std::sqrt(1496.0 / 340.0),
      1e-9);
}

TEST(CrlbTest, BoundScalesWithNoiseAndAmplitude) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const std::vector<double> depths{1.0, 5.0};
  auto b1 = DepthCramerRaoBound(
      plan, depths, std::vector<double>{1.0, 0.25}, kSigma2);
  auto b4 = DepthCramerRaoBound(
      plan, depths, std::vector<double>{1.0, 0.25}, 4 * kSigma2);
  auto b_half = DepthCramerRaoBound(
      plan, depths, std::vector<double>{0.5, 0.125}, kSigma2);
  ASSERT_TRUE(b1.ok() && b4.ok() && b_half.ok());
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR((*b4)[k], 2 * (*b1)[k], 1e-9 * (*b1)[k]);      // std ~ sigma
    EXPECT_NEAR((*b_half)[k], 2 * (*b1)[k], 1e-9 * (*b1)[k]);  // std ~ 1/a
  }
  // The weaker path is known less precisely.
  EXPECT_GT((*b1)[1], 3.0 * (*b1)[0]);
}

TEST(CrlbTest, WellSeparatedPathsApproachTheirSinglePathBounds) {
  // 15 m apart, far beyond the 2.3 m Rayleigh limit of a 64 MHz bandwidth:
  // the paths barely interact.
  const FrequencyPlan plan = FrequencyPlan::Default();
  auto bound = DepthCramerRaoBound(plan,
                                   std::vector<double>{2.0, 17.0},
                                   std::vector<double>{1.0, 0.25},
                                   kSigma2);
  ASSERT_TRUE(bound.ok());
  EXPECT_NEAR(
      (*bound)[0], SinglePathDepthBound(plan, 1.0, kSigma2), 0.1 * (*bound)[0]);
  EXPECT_NEAR((*bound)[1],
              SinglePathDepthBound(plan, 0.25, kSigma2),
              0.1 * (*bound)[1]);
}

TEST(CrlbTest, CloserPathsAreHarderToLocate) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  double previous = 0.0;
  for (double separation : {4.0, 2.0, 1.0, 0.5, 0.25}) {
    auto bound = DepthCramerRaoBound(plan,
                                     std::vector<double>{3.0, 3.0 + separation},
                                     std::vector<double>{1.0, 0.25},
                                     kSigma2);
    ASSERT_TRUE(bound.ok()) << separation;
    EXPECT_GT((*bound)[1], previous) << "separation " << separation;
    previous = (*bound)[1];
  }
}

TEST(CrlbTest, RealAmplitudesNeverLooserThanComplex) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const std::vector<double> depths{1.0, 4.0, 7.5};
  const std::vector<double> amps{1.0, 0.25, 1.0 / 16};
  auto real = DepthCramerRaoBound(plan, depths, amps, kSigma2);
  auto cplx = DepthCramerRaoBound(
      plan, depths, amps, kSigma2, AmplitudeModel::kComplex);
  ASSERT_TRUE(real.ok() && cplx.ok());
  for (int k = 0; k < 3; ++k) EXPECT_LE((*real)[k], (*cplx)[k]);
}

TEST(CrlbTest, SnrDefinitionUsesTheStrongestPath) {
  auto sigma2 = NoiseVarianceForSnr(30.0, std::vector<double>{0.25, -2.0, 1.0});
  ASSERT_TRUE(sigma2.ok());
  EXPECT_NEAR(*sigma2, 4.0 / 1000.0, 1e-15);
  const FrequencyPlan plan = FrequencyPlan::Default();
  auto at_snr = DepthCramerRaoBoundAtSnr(
      plan, std::vector<double>{5.0}, std::vector<double>{2.0}, 40.0);
  ASSERT_TRUE(at_snr.ok());
  EXPECT_NEAR(
      (*at_snr)[0], SinglePathDepthBound(plan, 2.0, 4e-4), 1e-9 * (*at_snr)[0]);
}

TEST(CrlbTest, RejectsMalformedInput) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const std::vector<double> one{1.0};
  const std::vector<double> two{1.0, 2.0};
  EXPECT_FALSE(DepthCramerRaoBound(plan, {}, {}, kSigma2).ok());
  EXPECT_FALSE(DepthCramerRaoBound(plan, two, one, kSigma2).ok());
  EXPECT_FALSE(DepthCramerRaoBound(plan, one, one, 0.0).ok());
  EXPECT_FALSE(DepthCramerRaoBound(plan, one, one, -1.0).ok());
  EXPECT_FALSE(
      DepthCramerRaoBound(plan, std::vector<double>{NAN}, one, kSigma2).ok());
  // Coincident paths and a zero amplitude are not identifiable.
  auto coincident = DepthCramerRaoBound(plan,
                                        std::vector<double>{2.0, 2.0},
                                        std::vector<double>{1.0, 0.5},
                                        kSigma2);
  EXPECT_FALSE(coincident.ok());
  EXPECT_NE(coincident.status().message().find("singular"), std::string::npos);
  EXPECT_FALSE(
      DepthCramerRaoBound(plan, two, std::vector<double>{1.0, 0.0}, kSigma2)
          .ok());
  // Two frequencies carry 4 real numbers: 3 real-amplitude paths need 6.
  auto small = FrequencyPlan::FirstHarmonics(2);
  ASSERT_TRUE(small.ok());
  auto too_many = DepthCramerRaoBound(*small,
                                      std::vector<double>{1, 5, 9},
                                      std::vector<double>{1, 1, 1},
                                      kSigma2);
  EXPECT_EQ(too_many.status().code(), StatusCode::kOutOfRange);
  EXPECT_FALSE(NoiseVarianceForSnr(30.0, {}).ok());
  EXPECT_FALSE(NoiseVarianceForSnr(30.0, std::vector<double>{0.0}).ok());
  EXPECT_FALSE(NoiseVarianceForSnr(INFINITY, one).ok());
  EXPECT_TRUE(std::isnan(SinglePathDepthBound(plan, 0.0, kSigma2)));
}

}  // namespace
}  // namespace tof
