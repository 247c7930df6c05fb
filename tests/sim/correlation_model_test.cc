#include "tof/sim/correlation_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "tof/units.h"

namespace tof::sim {
namespace {

constexpr double kF0 = 4.0e6;
const FrequencyPlan kPlan = FrequencyPlan::Default();

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("tof_corr_test_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

std::string Num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", v);
  return buffer;
}

TEST(CorrelationModelTest, IdealResponseIsThePhasorConvention) {
  const CorrelationModel model = CorrelationModel::Ideal(kPlan);
  for (int i = 0; i < kPlan.size(); ++i) {
    for (double t : {0.0, 3.1e-9, 47e-9, 201e-9}) {
      const Complex expected = std::polar(1.0, -kPlan.angular_frequency(i) * t);
      EXPECT_NEAR(
          std::abs(model.FourBucketResponse(i, t) - expected), 0.0, 1e-12)
          << "l = " << kPlan.harmonic(i) << " t = " << t;
    }
    EXPECT_EQ(model.FundamentalGain(i), Complex(1.0, 0.0));
  }
}

TEST(CorrelationModelTest, FinitePulseAttenuatesBySinc) {
  auto model = CorrelationModel::FinitePulse(kPlan, 5e-9);
  ASSERT_TRUE(model.ok());
  for (int i = 0; i < kPlan.size(); ++i) {
    const double x = std::numbers::pi * kPlan.frequency_hz(i) * 5e-9;
    const double sinc = std::sin(x) / x;
    EXPECT_NEAR(model->FundamentalGain(i).real(), sinc, 1e-12);
    EXPECT_NEAR(model->FundamentalGain(i).imag(), 0.0, 1e-12);
    const double t = 13e-9;
    EXPECT_NEAR(
        std::abs(model->FourBucketResponse(i, t) -
                 sinc * std::polar(1.0, -kPlan.angular_frequency(i) * t)),
        0.0,
        1e-12);
  }
  // l = 16 with 5 ns: 64 MHz * 5 ns = 0.32 cycles -> sinc = 0.839.
  EXPECT_NEAR(model->FundamentalGain(15).real(), 0.8394, 1e-3);
  EXPECT_FALSE(CorrelationModel::FinitePulse(kPlan, -1e-9).ok());
  EXPECT_FALSE(CorrelationModel::FinitePulse(kPlan, 300e-9).ok());
}

// Where each harmonic of c_l lands in the four-bucket phasor (the header's
// table): this is what decides which distortions self-compensation can undo.
TEST(CorrelationModelTest, HarmonicsAliasAsDocumented) {
  const double a = 0.05, psi = 0.7;
  const double w = kPlan.angular_frequency(0);
  const auto extra = [&](int order, double t) {
    auto model =
        CorrelationModel::WithHarmonics(kPlan, {{1, order, a, psi}}, 0.0);
    EXPECT_TRUE(model.ok());
    return model->FourBucketResponse(0, t) - std::polar(1.0, -w * t);
  };
  const Complex j(0, 1);
  for (double t : {0.0, 11e-9, 97e-9, 180e-9}) {
    // h = 5 = 4k+1: direct, on frequency 5 l.
    EXPECT_NEAR(std::abs(extra(5, t) - a * std::polar(1.0, -psi - 5 * w * t)),
                0,
                1e-12);
    // h = 3 = 4k+3: conjugate, on frequency -3 l.
    EXPECT_NEAR(
        std::abs(extra(3, t) - a * std::polar(1.0, psi + 3 * w * t)), 0, 1e-12);
    // h = 2: (1 + j) a cos(2 w t + psi); h = 4: (1 - j) a cos(4 w t + psi).
    EXPECT_NEAR(
        std::abs(extra(2, t) - (1.0 + j) * a * std::cos(2 * w * t + psi)),
        0,
        1e-12);
    EXPECT_NEAR(
        std::abs(extra(4, t) - (1.0 - j) * a * std::cos(4 * w * t + psi)),
        0,
        1e-12);
    // h = 0: constant tap imbalance (1 - j) a cos(psi).
    EXPECT_NEAR(
        std::abs(extra(0, t) - (1.0 - j) * a * std::cos(psi)), 0, 1e-12);
  }
}

TEST(CorrelationModelTest, OrderOneTermsSetTheFundamental) {
  auto model = CorrelationModel::WithHarmonics(kPlan, {{2, 1, 0.8, 0.3}}, 0.0);
  ASSERT_TRUE(model.ok());
  EXPECT_NEAR(
      std::abs(model->FundamentalGain(1) - std::polar(0.8, -0.3)), 0, 1e-12);
  EXPECT_EQ(model->FundamentalGain(0), Complex(1, 0));
}

TEST(CorrelationModelTest, HarmonicErrorsNameTheTerm) {
  auto bad = CorrelationModel::WithHarmonics(kPlan, {{17, 3, 0.1, 0}}, 0.0);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("l = 17 is not in the frequency plan"),
            std::string::npos)
      << bad.status().message();
  EXPECT_FALSE(
      CorrelationModel::WithHarmonics(kPlan, {{1, 40, 0.1, 0}}, 0).ok());
  EXPECT_FALSE(
      CorrelationModel::WithHarmonics(kPlan, {{1, 3, -0.1, 0}}, 0).ok());
  EXPECT_FALSE(
      CorrelationModel::WithHarmonics(kPlan, {{1, 3, NAN, 0}}, 0).ok());
}

TEST(CorrelationModelTest, DefaultDistortionIsAFewPercentAndNotSinusoidal) {
  auto model = CorrelationModel::DefaultDistorted(kPlan, 0.0);
  ASSERT_TRUE(model.ok());
  for (int i = 0; i < kPlan.size(); ++i) {
    double worst = 0.0;
    const double period = 1.0 / kPlan.frequency_hz(i);
    for (int k = 0; k < 400; ++k) {
      const double t = period * k / 400.0;
      worst = std::max(worst,
                       std::abs(model->Evaluate(i, t) -
                                std::cos(kPlan.angular_frequency(i) * t)));
    }
    EXPECT_GT(worst, 0.01) << "l = " << kPlan.harmonic(i);
    EXPECT_LT(worst, 0.06) << "l = " << kPlan.harmonic(i);
  }
}

TEST(CorrelationModelTest, TableFitRecoversAHarmonicModel) {
  auto truth = CorrelationModel::DefaultDistorted(kPlan, 5e-9);
  ASSERT_TRUE(truth.ok());
  // 1001 samples over one base period: >= 62 samples per cycle at 64 MHz.
  std::vector<double> delays;
  std::vector<std::vector<double>> values(kPlan.size());
  for (int k = 0; k < 1001; ++k) {
    const double t = 1e-9 + k * (1.0 / kF0) / 1001;
    delays.push_back(t);
    for (int i = 0; i < kPlan.size(); ++i)
      values[i].push_back(truth->Evaluate(i, t));
  }
  auto table = CorrelationModel::FromTable(kPlan, delays, values);
  ASSERT_TRUE(table.ok()) << table.status().ToString();
  EXPECT_EQ(table->kind(), "table");
  // The fit is normalised by the largest fundamental (l = 1, gain ~1).
  const double norm = std::abs(truth->FundamentalGain(0));
  for (int i = 0; i < kPlan.size(); ++i) {
    for (double t : {0.0, 7.7e-9, 123e-9}) {
      EXPECT_NEAR(std::abs(table->FourBucketResponse(i, t) -
                           truth->FourBucketResponse(i, t) / norm),
                  0.0,
                  1e-6)
          << "l = " << kPlan.harmonic(i);
    }
  }
}

TEST(CorrelationModelTest, CsvTableLoadsAndBadTablesAreNamed) {
  // A valid table: header + 64 delays of ideal cosines.
  std::string csv = "delay_s";
  for (int l = 1; l <= 16; ++l) {
    csv += ",c_";
    csv += std::to_string(l);
  }
  csv += "\n";
  const int k = 400;
  for (int s = 0; s < k; ++s) {
    const double t = s * (1.0 / kF0) / k;
    csv += Num(t);
    for (int l = 1; l <= 16; ++l) {
      csv += ',';
      csv += Num(0.5 * std::cos(kTwoPi * l * kF0 * t));
    }
    csv += "\n";
  }
  WriteFile(TempPath("ok.csv"), csv);
  auto model = CorrelationModel::FromCsv(kPlan, TempPath("ok.csv"));
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  EXPECT_NEAR(std::abs(model->FourBucketResponse(3, 20e-9) -
                       std::polar(1.0, -kPlan.angular_frequency(3) * 20e-9)),
              0.0,
              1e-4);

  WriteFile(TempPath("missing.csv"), "delay_s,c_1\n0,1\n1e-9,0.5\n");
  auto missing = CorrelationModel::FromCsv(kPlan, TempPath("missing.csv"));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("expected 17"), std::string::npos)
      << missing.status().message();

  std::string rows;
  for (int s = 0; s < 10; ++s) {
    const double t = (s == 5 ? 1.0 : s) * 25e-9;  // delay 5 goes backwards
    rows += Num(t);
    for (int l = 1; l <= 16; ++l) rows += ",0.1";
    rows += "\n";
  }
  WriteFile(TempPath("order.csv"), rows);
  auto order = CorrelationModel::FromCsv(kPlan, TempPath("order.csv"));
  ASSERT_FALSE(order.ok());
  EXPECT_NE(order.status().message().find("strictly increasing"),
            std::string::npos)
      << order.status().message();
  EXPECT_NE(order.status().message().find("line 6"), std::string::npos)
      << order.status().message();

  WriteFile(TempPath("text.csv"), "0,1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,x\n");
  auto text = CorrelationModel::FromCsv(kPlan, TempPath("text.csv"));
  ASSERT_FALSE(text.ok());
  EXPECT_NE(text.status().message().find("column 17"), std::string::npos)
      << text.status().message();

  // Too short: 10 samples over 10 ns.
  std::string shortcsv;
  for (int s = 0; s < 10; ++s) {
    shortcsv += Num(s * 1e-9);
    for (int l = 1; l <= 16; ++l) shortcsv += ",0.1";
    shortcsv += "\n";
  }
  WriteFile(TempPath("short.csv"), shortcsv);
  auto too_short = CorrelationModel::FromCsv(kPlan, TempPath("short.csv"));
  ASSERT_FALSE(too_short.ok());
  EXPECT_NE(too_short.status().message().find("less than one period"),
            std::string::npos)
      << too_short.status().message();
  EXPECT_FALSE(CorrelationModel::FromCsv(kPlan, TempPath("absent.csv")).ok());
}

TEST(CorrelationModelTest, HarmonicsCsv) {
  WriteFile(TempPath("h.csv"),
            "harmonic,order,amplitude,phase_rad\n# "
            "comment\n1,3,0.05,0.7\n\n2,5,0.01,0\n");
  auto model =
      CorrelationModel::FromHarmonicsCsv(kPlan, TempPath("h.csv"), 0.0);
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  ASSERT_GE(model->coefficients(0).size(), 4u);
  EXPECT_NEAR(
      std::abs(model->coefficients(0)[3] - std::polar(0.05, 0.7)), 0, 1e-12);

  WriteFile(TempPath("h_header.csv"), "l,order,amplitude\n1,3,0.05\n");
  auto header =
      CorrelationModel::FromHarmonicsCsv(kPlan, TempPath("h_header.csv"), 0);
  ASSERT_FALSE(header.ok());
  EXPECT_NE(header.status().message().find("header"), std::string::npos);

  WriteFile(TempPath("h_cols.csv"),
            "harmonic,order,amplitude,phase_rad\n1,3,0.05\n");
  auto cols =
      CorrelationModel::FromHarmonicsCsv(kPlan, TempPath("h_cols.csv"), 0);
  ASSERT_FALSE(cols.ok());
  EXPECT_NE(cols.status().message().find("line 2: has 3 columns"),
            std::string::npos)
      << cols.status().message();

  WriteFile(TempPath("h_l.csv"),
            "harmonic,order,amplitude,phase_rad\n20,3,0.05,0\n");
  auto l = CorrelationModel::FromHarmonicsCsv(kPlan, TempPath("h_l.csv"), 0);
  ASSERT_FALSE(l.ok());
  EXPECT_NE(l.status().message().find("l = 20"), std::string::npos);
}

}  // namespace
}  // namespace tof::sim
