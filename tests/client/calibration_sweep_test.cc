#include "tof/client/calibration_sweep.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "tof/io/npy.h"
#include "tof/self_compensation.h"
#include "tof/units.h"

namespace tof::client {
namespace {

TEST(IrfGainsFromSweepTest, RecoversGainsDespiteHarmonics) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const int eta = 201;
  std::vector<double> delays(eta);
  for (int k = 0; k < eta; ++k) delays[k] = k * (250e-9 / eta);
  PhasorVector gains(plan.size());
  PhasorMatrix measured(plan.size(), eta);
  const double amplitude = 2.5;
  for (int i = 0; i < plan.size(); ++i) {
    gains(i) = std::polar(0.9 - 0.01 * i, 0.05 * i);
    const double w = plan.angular_frequency(i);
    for (int k = 0; k < eta; ++k) {
      // Fundamental with the IRF gain plus a 3rd harmonic (conjugate side)
      // and a 2nd: the projection must ignore both.
      measured(i, k) =
          amplitude * (gains(i) * std::exp(Complex(0, -w * delays[k])) +
                       0.04 * std::exp(Complex(0, 3 * w * delays[k])) +
                       0.02 * std::exp(Complex(0, -2 * w * delays[k])));
    }
  }
  auto estimated = IrfGainsFromSweep(plan, measured, delays, amplitude);
  ASSERT_TRUE(estimated.ok()) << estimated.status().ToString();
  for (int i = 0; i < plan.size(); ++i) {
    EXPECT_NEAR(std::abs((*estimated)(i)-gains(i)), 0.0, 1e-9) << "l=" << i + 1;
  }
}

TEST(IrfGainsFromSweepTest, RejectsBadSweeps) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  std::vector<double> delays(20, 0.0);
  PhasorMatrix wrong(8, 20);
  wrong.setOnes();
  EXPECT_FALSE(IrfGainsFromSweep(plan, wrong, delays, 1.0).ok());
  PhasorMatrix zeros = PhasorMatrix::Zero(16, 20);
  EXPECT_FALSE(IrfGainsFromSweep(plan, zeros, delays, 1.0).ok());
  PhasorMatrix ones = PhasorMatrix::Ones(16, 20);
  EXPECT_FALSE(IrfGainsFromSweep(plan, ones, delays, 0.0).ok());
  ones(3, 4) = Complex(NAN, 0);
  EXPECT_FALSE(IrfGainsFromSweep(plan, ones, delays, 1.0).ok());
}

TEST(DepthPdfOnDelaysTest, HistogramOfTruthDepths) {
  sim::GroundTruth truth;
  truth.rows = 1;
  truth.cols = 4;
  truth.max_paths = 2;
  const float nan = NAN;
  // Pixel depths: {1, 5}, {5}, {5}, {12}: three at 5 m.
  truth.depth_m = {1, 5, 5, 12, 5, nan, nan, nan};
  std::vector<double> delays;
  for (int k = 0; k < 40; ++k) delays.push_back(DepthToDelay(0.5 * k));
  auto pdf = DepthPdfOnDelays(truth, delays, 0.0, 3);
  ASSERT_TRUE(pdf.ok()) << pdf.status().ToString();
  EXPECT_DOUBLE_EQ((*pdf)[2], 0.2);   // 1 m
  EXPECT_DOUBLE_EQ((*pdf)[10], 0.6);  // 5 m
  EXPECT_DOUBLE_EQ((*pdf)[24], 0.2);  // 12 m
  // Too little support for 4 frequencies.
  auto narrow = DepthPdfOnDelays(truth, delays, 0.0, 4);
  ASSERT_FALSE(narrow.ok());
  EXPECT_NE(narrow.status().message().find("--kind sc"), std::string::npos);
}

TEST(MakeBuildFromSweepRequestTest, ValidatesBeforeSimulating) {
  SweepRequestOptions o;
  o.id = "";
  EXPECT_FALSE(MakeBuildFromSweepRequest(o).ok());
  o.id = "../etc";
  EXPECT_FALSE(MakeBuildFromSweepRequest(o).ok());
  o.id = "default";
  o.kind = "magic";
  EXPECT_NE(MakeBuildFromSweepRequest(o).status().message().find("--kind"),
            std::string::npos);
  o.kind = "sc";
  o.metadata = {"no-equals-sign"};
  EXPECT_NE(MakeBuildFromSweepRequest(o).status().message().find("--meta"),
            std::string::npos);
}

TEST(MakeBuildFromSweepRequestTest, SimulatedSweepFeedsSelfCompensation) {
  SweepRequestOptions o;
  o.id = "default";
  o.steps = 64;
  o.simulation.rows = 16;
  o.simulation.cols = 16;
  o.metadata = {"site=lab"};
  auto request = MakeBuildFromSweepRequest(o);
  ASSERT_TRUE(request.ok()) << request.status().ToString();
  EXPECT_EQ(request->id(), "default");
  EXPECT_EQ(request->kind(), tof::v1::COMPENSATION_KIND_SC);
  EXPECT_EQ(request->delays_s().shape_size(), 1);
  EXPECT_EQ(request->delays_s().shape(0), 64u);
  ASSERT_EQ(request->measured().shape_size(), 2);
  EXPECT_EQ(request->measured().shape(0), 16u);
  EXPECT_EQ(request->measured().shape(1), 64u);
  EXPECT_EQ(request->measured().data().size(), 16u * 64u * 16u);
  EXPECT_EQ(request->irf_gains().shape(0), 16u);
  EXPECT_EQ(request->metadata().at("site"), "lab");
  EXPECT_TRUE(request->depth_pdf().data().empty());
}

TEST(MakeBuildFromSweepRequestTest, LoadsTofSimSweepFiles) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("tof_sweep_dir_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const int n = 16, eta = 40;
  std::vector<double> delays(eta);
  std::vector<std::complex<double>> measured(n * eta);
  for (int k = 0; k < eta; ++k) delays[k] = k * 250e-9 / eta;
  const FrequencyPlan plan = FrequencyPlan::Default();
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < eta; ++k) {
      measured[i * eta + k] =
          3.0 * std::exp(Complex(0, -plan.angular_frequency(i) * delays[k]));
    }
  }
  const std::vector<std::int64_t> delay_shape = {eta};
  const std::vector<std::int64_t> measured_shape = {n, eta};
  ASSERT_TRUE(
      io::WriteNpyFloat64(dir / "sweep_delays_s.npy", delay_shape, delays)
          .ok());
  ASSERT_TRUE(io::WriteNpyComplex128(
                  dir / "sweep_measured.npy", measured_shape, measured)
                  .ok());
  SweepRequestOptions o;
  o.id = "lab";
  o.sweep_dir = dir;
  auto request = MakeBuildFromSweepRequest(o);
  ASSERT_TRUE(request.ok()) << request.status().ToString();
  EXPECT_EQ(request->delays_s().shape(0), static_cast<std::uint64_t>(eta));
  EXPECT_EQ(request->measured().shape(0), 16u);
  EXPECT_EQ(request->measured().shape(1), static_cast<std::uint64_t>(eta));
  // Row-major on the wire: element (2, 5) is at 2 * eta + 5.
  std::complex<double> element;
  std::memcpy(
      &element,
      request->measured().data().data() + (2 * eta + 5) * sizeof(element),
      sizeof(element));
  EXPECT_EQ(element, measured[2 * eta + 5]);
  // IRF gains of a pure cosine sweep of amplitude 3 (target amplitude 1).
  std::complex<double> gain;
  std::memcpy(&gain,
              request->irf_gains().data().data() + 7 * sizeof(gain),
              sizeof(gain));
  EXPECT_NEAR(std::abs(gain - 3.0), 0.0, 1e-9);

  // A sweep of the wrong shape is refused, naming the file.
  const std::vector<std::int64_t> wrong_shape = {8, eta};
  ASSERT_TRUE(
      io::WriteNpyComplex128(
          dir / "sweep_measured.npy",
          wrong_shape,
          std::span<const std::complex<double>>(measured).first(8 * eta))
          .ok());
  Status s = MakeBuildFromSweepRequest(o).status();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("sweep_measured.npy"), std::string::npos)
      << s.message();
  std::filesystem::remove_all(dir);
  o.sweep_dir = dir;
  EXPECT_FALSE(MakeBuildFromSweepRequest(o).ok());
}

}  // namespace
}  // namespace tof::client
