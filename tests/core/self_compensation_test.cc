// Self-compensation (eq. 19), its PDF-weighted form (eq. 20-21) and the IRF
// gain correction, against a known harmonic distortion.

#include "tof/self_compensation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "support/phasor_model.h"
#include "tof/irf_calibration.h"
#include "tof/matrix_pencil.h"

namespace tof {
namespace {

// A correlation with a 3rd and 5th harmonic, sampled by the four buckets:
// the 3rd harmonic aliases to exp(+j 3 phi), the 5th to exp(-j 5 phi),
// phi = w_l t. Also a per-frequency complex gain (the IRF).
Complex DistortedPhasor(const FrequencyPlan& plan, int l, double delay_s) {
  const double phi = plan.angular_frequency(l) * delay_s;
  const Complex gain = std::polar(1.0 - 0.01 * l, 0.02 * l);
  return gain * (std::polar(1.0, -phi) + 0.06 * std::polar(1.0, 3 * phi + 0.4) +
                 0.02 * std::polar(1.0, -5 * phi + 1.1));
}

PhasorVector Distorted(const FrequencyPlan& plan, double depth_m) {
  PhasorVector x(plan.size());
  for (int l = 0; l < plan.size(); ++l) {
    x[l] = DistortedPhasor(plan, l, DepthToDelay(depth_m));
  }
  return x;
}

struct Sweep {
  std::vector<double> delays_s;
  PhasorMatrix measured;
};

Sweep SimulatedSweep(const FrequencyPlan& plan, int steps) {
  Sweep s;
  const double period = DepthToDelay(plan.unambiguous_range_m());
  s.measured.resize(plan.size(), steps);
  for (int k = 0; k < steps; ++k) {
    s.delays_s.push_back(period * k / steps);
    for (int l = 0; l < plan.size(); ++l) {
      s.measured(l, k) = DistortedPhasor(plan, l, s.delays_s[k]);
    }
  }
  return s;
}

// RMSE of single-path pencil depths over `depths`, optionally compensated.
double Rmse(const FrequencyPlan& plan,
            const std::vector<double>& depths,
            const PhasorMatrix* c) {
  auto pencil = std::move(*MakeMatrixPencilEstimator(plan));
  double sum = 0;
  for (double d : depths) {
    PhasorVector x = Distorted(plan, d);
    if (c != nullptr) x = (*c) * x;
    PixelPaths out;
    EXPECT_TRUE(pencil->Estimate(x, 1, &out).ok());
    const double e =
        testing::DepthError(out.depth_m[0], d, plan.unambiguous_range_m());
    sum += e * e;
  }
  return std::sqrt(sum / depths.size());
}

std::vector<double> OffGridDepths(double from, double to, int count) {
  std::vector<double> d;
  for (int i = 0; i < count; ++i)
    d.push_back(from + (to - from) * (i + 0.31) / count);
  return d;
}

TEST(SelfCompensation, IdealSweepGivesIdentity) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  std::vector<double> delays;
  for (int k = 0; k < 201; ++k) delays.push_back(250e-9 * k / 201);
  const PhasorMatrix ideal = IdealSensingMatrix(plan, delays);
  auto c = BuildSelfCompensation(plan, ideal, delays);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_LT((*c - PhasorMatrix::Identity(16, 16)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(SelfCompensation, RemovesHarmonicDistortion) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const Sweep sweep = SimulatedSweep(plan, 201);
  auto c = BuildSelfCompensation(plan, sweep.measured, sweep.delays_s);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  const auto depths = OffGridDepths(0.0, plan.unambiguous_range_m(), 97);
  const double before = Rmse(plan, depths, nullptr);
  const double after = Rmse(plan, depths, &*c);
  EXPECT_GT(before, 0.05) << "the distortion should cause a wiggling error";
  EXPECT_LT(after, before / 3) << "before " << before << " m, after " << after;
}

TEST(SelfCompensation, PdfWeightsNormaliseAndMask) {
  auto w = PdfWeights({0.0, 1e-5, 1.0, 3.0});
  ASSERT_TRUE(w.ok());
  // Normalised: 1e-5/4.00001 < 1e-4 is masked; sqrt of the rest.
  EXPECT_EQ((*w)[0], 0.0);
  EXPECT_EQ((*w)[1], 0.0);
  EXPECT_NEAR((*w)[2], std::sqrt(1.0 / 4.00001), 1e-9);
  EXPECT_NEAR((*w)[3], std::sqrt(3.0 / 4.00001), 1e-9);
  EXPECT_FALSE(PdfWeights({0.0, 0.0}).ok());
  EXPECT_FALSE(PdfWeights({1.0, -1.0}).ok());
  EXPECT_FALSE(PdfWeights({1.0, NAN}).ok());
}

TEST(SelfCompensation, PdfWeightingFavoursTheLikelyDepths) {
  // The PDF lives in the first half of the range (as in the paper).
  const FrequencyPlan plan = FrequencyPlan::Default();
  const Sweep sweep = SimulatedSweep(plan, 201);
  std::vector<double> pdf;
  const double half = DepthToDelay(plan.unambiguous_range_m() / 2);
  for (double t : sweep.delays_s)
    pdf.push_back(t < half ? 1.0 + 0.5 * std::sin(t * 1e8) : 0.0);
  auto plain = BuildSelfCompensation(plan, sweep.measured, sweep.delays_s);
  auto weighted =
      BuildPdfSelfCompensation(plan, sweep.measured, sweep.delays_s, pdf);
  ASSERT_TRUE(plain.ok());
  ASSERT_TRUE(weighted.ok()) << weighted.status().ToString();
  const auto likely =
      OffGridDepths(0.5, plan.unambiguous_range_m() / 2 - 0.5, 60);
  const double plain_rmse = Rmse(plan, likely, &*plain);
  const double weighted_rmse = Rmse(plan, likely, &*weighted);
  EXPECT_LE(weighted_rmse, plain_rmse)
      << "plain " << plain_rmse << " m, weighted " << weighted_rmse << " m";
}

TEST(SelfCompensation, RejectsBadSweeps) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  Sweep sweep = SimulatedSweep(plan, 201);
  std::vector<double> short_delays(sweep.delays_s.begin(),
                                   sweep.delays_s.end() - 1);
  EXPECT_FALSE(BuildSelfCompensation(plan, sweep.measured, short_delays).ok());
  // Every target at the same delay: Phi_l has rank 1 -> singular.
  std::vector<double> same(201, 10e-9);
  PhasorMatrix rank_one = IdealSensingMatrix(plan, same);
  auto singular = BuildSelfCompensation(plan, rank_one, same);
  ASSERT_FALSE(singular.ok());
  EXPECT_NE(singular.status().message().find("singular"), std::string::npos);
  // A full-rank measured sweep with every delay the same: Phi_I has rank 1,
  // and C would send every pixel to one depth.
  auto same_delays = BuildSelfCompensation(plan, sweep.measured, same);
  ASSERT_FALSE(same_delays.ok());
  EXPECT_NE(same_delays.status().message().find(
                "the sweep's delays do not excite every frequency"),
            std::string::npos)
      << same_delays.status().message();
  // A PDF whose support is one delay is singular too.
  std::vector<double> spike(201, 0.0);
  spike[10] = 1.0;
  EXPECT_FALSE(
      BuildPdfSelfCompensation(plan, sweep.measured, sweep.delays_s, spike)
          .ok());
  sweep.measured(3, 4) = Complex(NAN, 0);
  EXPECT_FALSE(
      BuildSelfCompensation(plan, sweep.measured, sweep.delays_s).ok());
  PhasorCube cube{1, 1, PhasorMatrix::Ones(16, 1)};
  EXPECT_FALSE(ApplyCompensation(PhasorMatrix::Identity(8, 8), &cube).ok());
}

TEST(SelfCompensation, ValidateRejectsUnusableMatrices) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const Sweep sweep = SimulatedSweep(plan, 201);
  StatusOr<PhasorMatrix> built =
      BuildSelfCompensation(plan, sweep.measured, sweep.delays_s);
  ASSERT_TRUE(built.ok()) << built.status().ToString();
  EXPECT_TRUE(ValidateCompensation(*built, 16, /*invertible=*/true).ok());

  const PhasorMatrix zero = PhasorMatrix::Zero(16, 16);
  Status s = ValidateCompensation(zero, 16, /*invertible=*/false);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "compensation matrix is zero");
  const PhasorMatrix huge = 1e300 * PhasorMatrix::Identity(16, 16);
  s = ValidateCompensation(huge, 16, /*invertible=*/false);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(),
            "compensation matrix has a gain (singular value) of 1e+300, above "
            "the 1e+12 that keeps amplitudes representable");
  // Rank 1: unusable as eq. 19's C, allowed where the PDF restricts it.
  PhasorMatrix rank_one = PhasorMatrix::Zero(16, 16);
  rank_one.col(0).setOnes();
  s = ValidateCompensation(rank_one, 16, /*invertible=*/true);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("singular"), std::string::npos) << s.message();
  EXPECT_TRUE(ValidateCompensation(rank_one, 16, /*invertible=*/false).ok());
}

TEST(IrfCalibration, MeasuredGainsUndoTheResponse) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  PhasorVector response(16);
  for (int l = 0; l < 16; ++l)
    response[l] = std::polar(0.9 - 0.03 * l, 0.1 * l);
  auto scaled = [&](double depth, double a) {
    PhasorVector x = testing::IdealPhasors(plan, {{depth, a}});
    return PhasorVector(response.cwiseProduct(x));
  };
  auto gains = MeasureIrfGains(scaled(2.0, 0.5), plan, 2.0, 0.5);
  ASSERT_TRUE(gains.ok()) << gains.status().ToString();
  EXPECT_TRUE(testing::VectorsNear(*gains, response, 1e-12));
  PhasorCube cube{1, 1, scaled(13.0, 1.0)};
  ASSERT_TRUE(ApplyIrfGains(*gains, &cube).ok());
  EXPECT_TRUE(testing::VectorsNear(
      cube.data.col(0), testing::IdealPhasors(plan, {{13.0, 1.0}}), 1e-12));
}

TEST(IrfCalibration, RejectsSingularGains) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  PhasorVector gains = PhasorVector::Ones(16);
  gains[7] = 0;
  PhasorCube cube{1, 1, PhasorMatrix::Ones(16, 1)};
  const Status s = ApplyIrfGains(gains, &cube);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(),
            "irf: gain 7 has magnitude 0, below 1e-12 (singular calibration)");
  gains[7] = 1e-300;  // not zero, and no more usable
  EXPECT_EQ(ApplyIrfGains(gains, &cube).message(),
            "irf: gain 7 has magnitude 1e-300, below 1e-12 (singular "
            "calibration)");
  EXPECT_FALSE(ApplyIrfGains(PhasorVector::Ones(4), &cube).ok());
  EXPECT_FALSE(MeasureIrfGains(PhasorVector::Ones(16), plan, -1.0, 1.0).ok());
  EXPECT_FALSE(MeasureIrfGains(PhasorVector::Ones(16), plan, 1.0, 0.0).ok());
}

}  // namespace
}  // namespace tof
