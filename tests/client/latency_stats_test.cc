#include "tof/client/latency_stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <vector>

namespace tof::client {
namespace {

TEST(PercentileTest, NearestRankDefinition) {
  const std::vector<double> four = {4, 1, 3, 2};
  EXPECT_EQ(*Percentile(four, 50), 2);
  EXPECT_EQ(*Percentile(four, 25), 1);
  EXPECT_EQ(*Percentile(four, 26), 2);
  EXPECT_EQ(*Percentile(four, 75), 3);
  EXPECT_EQ(*Percentile(four, 100), 4);
  std::vector<double> hundred(100);
  std::iota(hundred.begin(), hundred.end(), 1.0);  // 1..100
  EXPECT_EQ(*Percentile(hundred, 99), 99);
  EXPECT_EQ(*Percentile(hundred, 95), 95);
  EXPECT_EQ(*Percentile(hundred, 99.5), 100);
  EXPECT_EQ(*Percentile({7.0}, 1), 7);
}

TEST(PercentileTest, RejectsBadInput) {
  EXPECT_FALSE(Percentile({}, 50).ok());
  EXPECT_FALSE(Percentile({1.0}, 0).ok());
  EXPECT_FALSE(Percentile({1.0}, 100.1).ok());
  EXPECT_FALSE(Percentile({1.0, NAN}, 50).ok());
}

TEST(SummarizeTest, AllFieldsFromOneSort) {
  std::vector<double> samples(1000);
  for (int i = 0; i < 1000; ++i) samples[i] = 0.001 * (1000 - i);  // 1 ms..1 s
  const LatencySummary s = Summarize(samples);
  EXPECT_EQ(s.count, 1000u);
  EXPECT_DOUBLE_EQ(s.p50_s, 0.5);
  EXPECT_DOUBLE_EQ(s.p95_s, 0.95);
  EXPECT_DOUBLE_EQ(s.p99_s, 0.99);
  EXPECT_DOUBLE_EQ(s.max_s, 1.0);
  EXPECT_NEAR(s.mean_s, 0.5005, 1e-12);
}

TEST(SummarizeTest, EmptyIsAllZero) {
  const LatencySummary s = Summarize({});
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.max_s, 0);
}

}  // namespace
}  // namespace tof::client
