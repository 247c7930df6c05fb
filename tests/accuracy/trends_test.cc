// Trends the paper reports, asserted on quick fixed-seed variants of the
// harness's experiments (label accuracy):
//  - the depth error falls as the number of frequencies rises (Table I, and
//    Fig. 13 on the ideal model);
//  - SC and SC+Cadzow lower the error under the simulator's harmonic
//    distortion (Table III);
//  - the matrix pencil beats the IDFT on the second path (Table II);
// and that the batch kernels score as the reference implementations (Fig. 12
// times both).

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "sim_common.h"
#include "tof/accuracy/ideal_experiments.h"
#include "tof/accuracy/sim_bench.h"

namespace tof::accuracy {
namespace {

using internal::EvalSpec;
using internal::Evaluate;
using internal::Spaced;
using R = Refinement;

const SimBench& Bench() {
  static const SimBench* bench = [] {
    auto b = SimBench::Create({});
    EXPECT_TRUE(b.ok()) << b.status().ToString();
    return new SimBench(std::move(*b));
  }();
  return *bench;
}

std::vector<std::vector<sim::ScenePath>> SingleTargets(int n) {
  std::vector<std::vector<sim::ScenePath>> pixels;
  for (double d : Spaced(0.0, Bench().plan().unambiguous_range_m(), n)) {
    pixels.push_back({{d, 1.0}});
  }
  return pixels;
}

std::vector<std::vector<sim::ScenePath>> TwoPaths(int n) {
  std::vector<std::vector<sim::ScenePath>> pixels;
  for (double d : Spaced(3.0, 35.0, n))
    pixels.push_back({{1.0, 1.0}, {d, 0.25}});
  return pixels;
}

TEST(TrendsTest, ErrorFallsWithTheNumberOfFrequencies) {
  std::vector<EvalSpec> specs;
  const std::vector<int> counts = {1, 2, 4, 8, 16};
  for (int n : counts) {
    specs.push_back({{"MP", Method::kMatrixPencil, {R::kIrf}, false, 0}, n, 1});
    specs.push_back({{"IDFT", Method::kIdft, {R::kIrf}, false, 1000}, n, 1});
    specs.push_back(
        {{"MP+polish", Method::kMatrixPencil, {R::kIrf}, true, 0}, n, 1});
  }
  auto eval = Evaluate(Bench(), specs, SingleTargets(100), 1, 21);
  ASSERT_TRUE(eval.ok()) << eval.status().ToString();
  const auto rmse = [&](int method, std::size_t i) {
    return eval->stats[3 * i + method][0].rmse();
  };
  // MP + polish falls at every step. The plain pencil and the IDFT fall at
  // every step from N = 2 on; from N = 1 to 2 the pencil's error rises on
  // this simulated sensor (measured 16.9 -> 20.7 cm, docs/accuracy.md) and
  // the IDFT cannot locate a peak from one coefficient (|x_n| is flat), so
  // the first step is asserted for the polished pencil only.
  for (std::size_t i = 1; i < counts.size(); ++i) {
    EXPECT_LT(rmse(2, i), rmse(2, i - 1)) << "MP+polish N=" << counts[i];
    if (i >= 2) {
      EXPECT_LT(rmse(0, i), rmse(0, i - 1)) << "MP N=" << counts[i];
      EXPECT_LT(rmse(1, i), rmse(1, i - 1)) << "IDFT N=" << counts[i];
    }
  }
  // From 1 to 16 frequencies: at least a factor 5 (the paper: 17x).
  EXPECT_LT(5 * rmse(0, 4), rmse(0, 0));
  EXPECT_LT(5 * rmse(2, 4), rmse(2, 0));
}

TEST(TrendsTest, ErrorFallsWithFrequenciesOnTheIdealModelAtEverySnr) {
  SnrSweepOptions options;
  options.trials = 100;
  options.snrs_db = {20, 40};
  options.frequency_counts = {4, 8, 16};
  auto points = RunSnrSweepTrials(options);
  ASSERT_TRUE(points.ok()) << points.status().ToString();
  for (int paths : {1, 2}) {
    for (double snr : options.snrs_db) {
      double previous = INFINITY;
      for (int n : options.frequency_counts) {
        for (const SnrPoint& p : *points) {
          if (p.paths != paths || p.snr_db != snr || p.frequencies != n)
            continue;
          ASSERT_TRUE(p.supported);
          EXPECT_LT(p.pencil.rmse(), previous)
              << "P=" << paths << " SNR " << snr << " N=" << n;
          previous = p.pencil.rmse();
        }
      }
    }
  }
}

TEST(TrendsTest, SelfCompensationAndCadzowLowerTheErrorUnderDistortion) {
  const std::vector<EvalSpec> specs = {
      {{"raw", Method::kMatrixPencil, {R::kIrf}, false, 0}, 16, 1},
      {{"SC", Method::kMatrixPencil, {R::kSelfCompensation}, false, 0}, 16, 1},
      {{"SC+Cadzow",
        Method::kMatrixPencil,
        {R::kSelfCompensation, R::kCadzow},
        false,
        0},
       16,
       1},
  };
  auto one = Evaluate(Bench(), specs, SingleTargets(100), 2, 22);
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  const double raw = one->stats[0][0].rmse();
  EXPECT_LT(one->stats[1][0].rmse(), raw) << "SC, one path";
  EXPECT_LT(one->stats[2][0].rmse(), raw) << "SC+Cadzow, one path";

  std::vector<EvalSpec> two_specs = specs;
  for (auto& s : two_specs) s.max_paths = 2;
  auto two = Evaluate(Bench(), two_specs, TwoPaths(50), 2, 23);
  ASSERT_TRUE(two.ok()) << two.status().ToString();
  for (int k = 0; k < 2; ++k) {
    EXPECT_LT(two->stats[2][k].rmse(), two->stats[0][k].rmse())
        << "SC+Cadzow, two paths, path " << k + 1;
  }
}

TEST(TrendsTest, MatrixPencilBeatsIdftOnTheSecondPath) {
  const std::vector<EvalSpec> specs = {
      {{"MP", Method::kMatrixPencil, {R::kIrf}, false, 0}, 16, 2},
      {{"IDFT", Method::kIdft, {R::kIrf}, false, 1000}, 16, 2},
  };
  auto eval = Evaluate(Bench(), specs, TwoPaths(50), 2, 24);
  ASSERT_TRUE(eval.ok()) << eval.status().ToString();
  const ErrorStats& mp = eval->stats[0][1];
  const ErrorStats& idft = eval->stats[1][1];
  EXPECT_EQ(mp.misses(), 0);
  // A missed second path counts against the IDFT.
  EXPECT_LT(mp.rmse(), idft.rmse());
  EXPECT_GE(mp.FractionWithin(0.25), idft.FractionWithin(0.25));
}

TEST(TrendsTest, PolishingLowersTheErrorAfterSelfCompensation) {
  const std::vector<EvalSpec> specs = {
      {{"SC", Method::kMatrixPencil, {R::kSelfCompensation}, false, 0}, 16, 2},
      {{"SC+polish", Method::kMatrixPencil, {R::kSelfCompensation}, true, 0},
       16,
       2},
  };
  auto eval = Evaluate(Bench(), specs, TwoPaths(50), 2, 25);
  ASSERT_TRUE(eval.ok()) << eval.status().ToString();
  for (int k = 0; k < 2; ++k) {
    EXPECT_LT(eval->stats[1][k].rmse(), eval->stats[0][k].rmse()) << k;
  }
}

// The "batched" rows of Fig. 12 run the service's kernels; they must score
// as the reference (depth RMSE within 5 %, the kernels' stated tolerance on
// noisy data), or the figure would time something else.
TEST(TrendsTest, BatchKernelsScoreAsTheReference) {
  const std::vector<EvalSpec> specs = {
      {{"MP", Method::kMatrixPencil, {R::kIrf}, false, 0}, 16, 2},
      {{"MP batched", Method::kMatrixPencil, {R::kIrf}, false, 0, true}, 16, 2},
      {{"MP+polish", Method::kMatrixPencil, {R::kIrf}, true, 0}, 16, 2},
      {{"MP+polish batched", Method::kMatrixPencil, {R::kIrf}, true, 0, true},
       16,
       2},
  };
  auto eval = Evaluate(Bench(), specs, TwoPaths(50), 2, 27);
  ASSERT_TRUE(eval.ok()) << eval.status().ToString();
  for (int reference : {0, 2}) {
    for (int k = 0; k < 2; ++k) {
      const double want = eval->stats[reference][k].rmse();
      EXPECT_NEAR(eval->stats[reference + 1][k].rmse(), want, 0.05 * want)
          << specs[reference + 1].method.label << ", path " << k;
    }
  }
  // Only the matrix pencil has batch kernels.
  const std::vector<EvalSpec> idft = {
      {{"IDFT batched", Method::kIdft, {R::kIrf}, false, 1000, true}, 16, 1}};
  EXPECT_FALSE(Evaluate(Bench(), idft, TwoPaths(2), 1, 27).ok());
}

}  // namespace
}  // namespace tof::accuracy
