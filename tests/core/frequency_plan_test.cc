#include "tof/frequency_plan.h"

#include <gtest/gtest.h>

#include "tof/mosaic_tile.h"
#include "tof/units.h"

namespace tof {
namespace {

TEST(Units, DepthDelayPhaseRoundTrip) {
  EXPECT_NEAR(UnambiguousRange(4e6), 37.474, 1e-3);
  EXPECT_DOUBLE_EQ(DelayToDepth(DepthToDelay(12.5)), 12.5);
  // A full phase turn at f is the unambiguous range at f (eq. 1).
  EXPECT_NEAR(PhaseToDepth(kTwoPi, 4e6), UnambiguousRange(4e6), 1e-9);
  EXPECT_NEAR(
      DelayToPhase(DepthToDelay(UnambiguousRange(8e6)), 8e6), kTwoPi, 1e-12);
}

TEST(FrequencyPlan, DefaultIsSixteenHarmonicsOfFourMegahertz) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  ASSERT_EQ(plan.size(), 16);
  EXPECT_DOUBLE_EQ(plan.frequency_hz(0), 4e6);
  EXPECT_DOUBLE_EQ(plan.frequency_hz(15), 64e6);
  EXPECT_TRUE(plan.IsUniform());
  EXPECT_EQ(plan.HarmonicStep(), 1);
  EXPECT_NEAR(plan.unambiguous_range_m(), 37.474, 1e-3);
}

TEST(FrequencyPlan, SubsetsAndTheirRange) {
  auto even = FrequencyPlan::Create(4e6, {2, 4, 6, 8});
  ASSERT_TRUE(even.ok());
  EXPECT_EQ(even->HarmonicStep(), 2);
  EXPECT_NEAR(even->unambiguous_range_m(), UnambiguousRange(8e6), 1e-9);
  auto sparse = FrequencyPlan::Create(4e6, {1, 2, 4, 8, 16});
  ASSERT_TRUE(sparse.ok());
  EXPECT_FALSE(sparse->IsUniform());
  EXPECT_EQ(sparse->IndexOf(8), 3);
  EXPECT_EQ(sparse->IndexOf(3), -1);
}

TEST(FrequencyPlan, RejectsBadInput) {
  EXPECT_FALSE(FrequencyPlan::Create(0, {1}).ok());
  EXPECT_FALSE(FrequencyPlan::Create(-4e6, {1}).ok());
  EXPECT_FALSE(FrequencyPlan::Create(4e6, {}).ok());
  EXPECT_FALSE(FrequencyPlan::Create(4e6, {0, 1}).ok());
  auto unsorted = FrequencyPlan::Create(4e6, {1, 3, 2});
  ASSERT_FALSE(unsorted.ok());
  EXPECT_NE(unsorted.status().message().find("strictly increasing"),
            std::string::npos);
  EXPECT_FALSE(FrequencyPlan::FirstHarmonics(0).ok());
}

TEST(MosaicTile, DefaultCoversTheDefaultPlan) {
  const MosaicTile tile = MosaicTile::Default();
  EXPECT_EQ(tile.height(), 4);
  EXPECT_EQ(tile.width(), 4);
  EXPECT_EQ(tile.harmonic_at(0, 0), 1);
  EXPECT_EQ(tile.harmonic_at(3, 3), 16);
  EXPECT_TRUE(tile.Validate(FrequencyPlan::Default()).ok());
}

TEST(MosaicTile, ReportsUncoveredAndUnknownHarmonics) {
  auto tile = MosaicTile::Create(2, 2, {1, 2, 3, 3});
  ASSERT_TRUE(tile.ok());
  const FrequencyPlan plan = *FrequencyPlan::FirstHarmonics(4);
  const Status uncovered = tile->Validate(plan);
  EXPECT_EQ(uncovered.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(uncovered.message().find("harmonic 4"), std::string::npos)
      << uncovered.message();
  const Status unknown = tile->Validate(*FrequencyPlan::FirstHarmonics(2));
  EXPECT_NE(unknown.message().find("not in the frequency plan"),
            std::string::npos);
  EXPECT_FALSE(MosaicTile::Create(2, 2, {1, 2, 3}).ok());
  EXPECT_FALSE(MosaicTile::Create(0, 2, {}).ok());
  EXPECT_FALSE(MosaicTile::ForPlan(plan, 3, 3).ok());
  EXPECT_TRUE(MosaicTile::ForPlan(plan, 1, 4).ok());
}

}  // namespace
}  // namespace tof
