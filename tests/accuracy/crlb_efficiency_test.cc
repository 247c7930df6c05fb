// The polished matrix pencil reaches the Cramer-Rao bound on the ideal
// model: fixed-seed Monte Carlo, 1000 trials per case, P = 1, 2, 3 paths
// (amplitudes 1, 1/4, 1/16, separations 2-8 m), SNR 30 and 40 dB.

#include <gtest/gtest.h>

#include <cstdio>

#include "tof/accuracy/ideal_experiments.h"

namespace tof::accuracy {
namespace {

TEST(CrlbEfficiencyTest, PolishedPencilIsWithinTenPercentOfTheBound) {
  EfficiencyOptions options;  // 1000 trials, seed 20261213
  ASSERT_GE(options.trials, 500);
  auto rows = RunEfficiencyTrials(options);
  ASSERT_TRUE(rows.ok()) << rows.status().ToString();
  ASSERT_EQ(rows->size(), 2u * (1 + 2 + 3));
  for (const EfficiencyRow& r : *rows) {
    const double polished = r.polished.ratio_to_crlb();
    const double pencil = r.pencil.ratio_to_crlb();
    std::printf(
        "P=%d SNR=%2.0f dB path %d: CRLB %.3f mm, pencil %.2fx, "
        "polished %.3fx\n",
        r.paths,
        r.snr_db,
        r.path + 1,
        1e3 * r.pencil.crlb(),
        pencil,
        polished);
    EXPECT_EQ(r.polished.count(), options.trials);
    EXPECT_LE(polished, 1.1)
        << "P=" << r.paths << " SNR " << r.snr_db << " path " << r.path + 1;
    // The bound is a bound: a ratio far below 1 would mean a broken CRLB
    // or a broken error measure.
    EXPECT_GE(polished, 0.9) << "P=" << r.paths << " path " << r.path + 1;
    // The gap the polishing closes: the plain pencil is well above it.
    EXPECT_GT(pencil, 1.8) << "P=" << r.paths << " path " << r.path + 1;
  }
}

}  // namespace
}  // namespace tof::accuracy
