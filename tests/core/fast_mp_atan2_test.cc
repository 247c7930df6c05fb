// The fast matrix pencil kernel's vector atan2 (the depth of every path
// comes from it) against std::atan2: within 4 ulp of the result over random
// arguments of every sign and scale, exact on the axes. White-box: the
// kernel source is compiled here for the baseline instruction set.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#define TOF_FAST_MP_NAMESPACE atan2_test
#define TOF_FAST_MP_ENTRY FastMpKernelUnderTest
#define TOF_FAST_MP_VECTOR_LANES 2
#include "../../core/src/fast_matrix_pencil_kernel.inc"

namespace tof::internal {
namespace {

using atan2_test::Atan2;
using atan2_test::Vec;

constexpr int kLanes = sizeof(Vec) / sizeof(double);

// Ulps between a and b at the scale of b.
double UlpDistance(double a, double b) {
  const double ulp = std::nextafter(std::abs(b), INFINITY) - std::abs(b);
  return std::abs(a - b) /
         std::max(ulp, std::numeric_limits<double>::denorm_min());
}

TEST(FastMpAtan2, WithinFourUlpOfStdAtan2) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  std::uniform_real_distribution<double> log_scale(-30.0, 30.0);
  double worst = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    Vec y;
    Vec x;
    for (int lane = 0; lane < kLanes; ++lane) {
      const double r = std::pow(10.0, log_scale(rng));
      const double a = angle(rng);
      y[lane] = r * std::sin(a);
      x[lane] = r * std::cos(a);
    }
    const Vec got = Atan2(y, x);
    for (int lane = 0; lane < kLanes; ++lane) {
      const double want = std::atan2(y[lane], x[lane]);
      const double ulps = UlpDistance(got[lane], want);
      worst = std::max(worst, ulps);
      ASSERT_LE(ulps, 4.0) << "atan2(" << y[lane] << ", " << x[lane]
                           << ") = " << got[lane] << ", std " << want;
    }
  }
  std::printf("worst: %.2f ulp\n", worst);
}

TEST(FastMpAtan2, AxesDiagonalsAndOrigin) {
  const double y_in[] = {0.0, 1.0, 0.0, -1.0, 1.0, 1.0, -1.0, -1.0};
  const double x_in[] = {1.0, 0.0, -1.0, 0.0, 1.0, -1.0, 1.0, -1.0};
  for (int start = 0; start < 8; start += kLanes) {
    Vec y;
    Vec x;
    for (int lane = 0; lane < kLanes; ++lane) {
      y[lane] = y_in[(start + lane) % 8];
      x[lane] = x_in[(start + lane) % 8];
    }
    const Vec got = Atan2(y, x);
    for (int lane = 0; lane < kLanes; ++lane) {
      EXPECT_LE(UlpDistance(got[lane], std::atan2(y[lane], x[lane])), 1.0)
          << "atan2(" << y[lane] << ", " << x[lane] << ")";
    }
  }
  Vec zero{};
  EXPECT_EQ(Atan2(zero, zero)[0], 0.0);
}

}  // namespace
}  // namespace tof::internal
