#include "tof/pipeline.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include "support/phasor_model.h"
#include "tof/path_count.h"
#include "tof/self_compensation.h"
#include "tof/units.h"
#include "tof/worker_pool.h"

namespace tof {
namespace {

// A raw four-tap frame whose macro-pixel p holds `paths_of(p)`.
std::vector<float> Frame(
    const PipelineConfig& config,
    int mrows,
    int mcols,
    const std::function<std::vector<testing::Path>(int)>& paths_of) {
  const MosaicTile& tile = config.tile;
  const int rows = mrows * tile.height(), cols = mcols * tile.width();
  std::vector<float> s(static_cast<std::size_t>(rows) * cols * 4);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int p = (r / tile.height()) * mcols + c / tile.width();
      const PhasorVector x = testing::IdealPhasors(config.plan, paths_of(p));
      const Complex v = x[config.plan.IndexOf(
          tile.harmonic_at(r % tile.height(), c % tile.width()))];
      float* t = &s[(static_cast<std::size_t>(r) * cols + c) * 4];
      t[0] = 1000 + 0.5f * v.real();
      t[1] = 1000 - 0.5f * v.real();
      t[2] = 1000 - 0.5f * v.imag();
      t[3] = 1000 + 0.5f * v.imag();
    }
  }
  return s;
}

TEST(WorkerPool, ParallelForCoversEveryIndexOnceEvenWhenNested) {
  WorkerPool pool(2);
  std::vector<std::atomic<int>> hits(10000);
  pool.ParallelFor(100, 7, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      pool.ParallelFor(100, 9, [&](std::size_t b2, std::size_t e2) {
        for (std::size_t j = b2; j < e2; ++j) hits[i * 100 + j]++;
      });
    }
  });
  for (auto& h : hits) ASSERT_EQ(h.load(), 1);
}

TEST(Pipeline, TwoPathFrameOnThePool) {
  PipelineConfig config;
  config.max_paths = 2;
  auto pipeline = Pipeline::Create(config, nullptr);
  ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
  const int mrows = 6, mcols = 5;
  auto truth = [](int p) {
    return std::vector<testing::Path>{{1.0 + 0.2 * p, 1.0},
                                      {12.0 + 0.3 * p, 0.25}};
  };
  std::vector<float> samples = Frame(config, mrows, mcols, truth);
  WorkerPool pool(2);
  DepthMaps maps;
  StageTimings timings;
  ASSERT_TRUE((*pipeline)
                  ->Run({mrows * 4, mcols * 4, SampleLayout::kFourTap, samples},
                        &pool,
                        &maps,
                        &timings)
                  .ok());
  ASSERT_EQ(maps.rows, mrows);
  ASSERT_EQ(maps.cols, mcols);
  for (int p = 0; p < mrows * mcols; ++p) {
    EXPECT_EQ(maps.path_count[p], 2);
    EXPECT_NEAR(maps.depth(0, p / mcols, p % mcols), truth(p)[0].depth_m, 2e-3);
    EXPECT_NEAR(maps.depth(1, p / mcols, p % mcols), truth(p)[1].depth_m, 2e-2);
    EXPECT_NEAR(maps.amplitude[maps.plane_size() + p], 0.25, 1e-2);
    EXPECT_LT(maps.residual[p], 1e-3);
  }
  EXPECT_GE(timings.decode_s, 0.0);
  EXPECT_GT(timings.estimate_s, 0.0);
}

TEST(Pipeline, FewerPathsThanConfiguredLeaveNaNPlanes) {
  PipelineConfig config;
  config.max_paths = 3;
  config.matrix_pencil.estimate_path_count = true;
  auto pipeline = std::move(*Pipeline::Create(config, nullptr));
  std::vector<float> samples = Frame(config, 1, 2, [](int p) {
    return p == 0 ? std::vector<testing::Path>{{5.0, 1.0}}
                  : std::vector<testing::Path>{{2.0, 1.0}, {8.0, 0.5}};
  });
  DepthMaps maps;
  ASSERT_TRUE(
      pipeline->Run({4, 8, SampleLayout::kFourTap, samples}, nullptr, &maps)
          .ok());
  EXPECT_EQ(maps.path_count[0], 1);
  EXPECT_EQ(maps.path_count[1], 2);
  EXPECT_NEAR(maps.depth(0, 0, 0), 5.0, 2e-3);
  EXPECT_TRUE(std::isnan(maps.depth(1, 0, 0)));
  EXPECT_TRUE(std::isnan(maps.depth(2, 0, 1)));
  EXPECT_EQ(maps.amplitude[2 * maps.plane_size() + 1], 0.0f);
}

TEST(Pipeline, RefinementsRunInOrderWithTheCalibration) {
  PipelineConfig config;
  config.refinements = {
      Refinement::kIrf, Refinement::kSelfCompensation, Refinement::kCadzow};
  auto calibration = std::make_shared<CalibrationData>();
  calibration->id = "unit";
  calibration->irf_gains = PhasorVector::Constant(16, Complex(2.0, 0.0));
  calibration->compensation = PhasorMatrix::Identity(16, 16);
  auto pipeline = Pipeline::Create(config, calibration);
  ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
  std::vector<float> samples = Frame(config, 1, 1, [](int) {
    return std::vector<testing::Path>{{7.0, 2.0}};
  });
  DepthMaps maps;
  ASSERT_TRUE((*pipeline)
                  ->Run({4, 4, SampleLayout::kFourTap, samples}, nullptr, &maps)
                  .ok());
  EXPECT_NEAR(maps.depth(0, 0, 0), 7.0, 5e-3);
  EXPECT_NEAR(maps.amplitude[0], 1.0, 1e-2);  // the IRF gain of 2 divided out
}

// PDF-weighted self-compensation applies the calibration's PDF matrix (eq.
// 21), not the plain one (eq. 19): a frame mixed by M (here a pure 1 m
// delay, X_l -> X_l exp(-j w_l 2 (1 m) / c)) is put right only by the
// matrix that undoes M, whichever refinement holds it.
TEST(Pipeline, PdfSelfCompensationAppliesThePdfMatrix) {
  PipelineConfig config;
  const int n = config.plan.size();
  PhasorMatrix mixing = PhasorMatrix::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    mixing(i, i) =
        std::polar(1.0, -config.plan.angular_frequency(i) * DepthToDelay(1.0));
  }
  const double truth_m = 7.3;
  std::vector<float> samples = Frame(config, 1, 1, [](int) {
    return std::vector<testing::Path>{{7.3, 1.0}};
  });
  // Re-mix the ideal frame's phasors by M, tap by tap.
  const PhasorVector ideal =
      testing::IdealPhasors(config.plan, {{truth_m, 1.0}});
  const PhasorVector mixed = mixing * ideal;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      const Complex v =
          mixed[config.plan.IndexOf(config.tile.harmonic_at(r, c))];
      float* t = &samples[(static_cast<std::size_t>(r) * 4 + c) * 4];
      t[0] = 1000 + 0.5f * v.real();
      t[1] = 1000 - 0.5f * v.real();
      t[2] = 1000 - 0.5f * v.imag();
      t[3] = 1000 + 0.5f * v.imag();
    }
  }
  auto calibration = std::make_shared<CalibrationData>();
  calibration->id = "pdf";
  calibration->compensation = PhasorMatrix::Identity(n, n);
  calibration->pdf_compensation = mixing.inverse();
  auto depth_with = [&](Refinement refinement) {
    PipelineConfig c = config;
    c.max_paths = 1;
    c.refinements = {refinement};
    auto pipeline = Pipeline::Create(c, calibration);
    EXPECT_TRUE(pipeline.ok()) << pipeline.status().ToString();
    DepthMaps maps;
    EXPECT_TRUE(
        (*pipeline)
            ->Run({4, 4, SampleLayout::kFourTap, samples}, nullptr, &maps)
            .ok());
    return maps.depth(0, 0, 0);
  };
  EXPECT_NEAR(depth_with(Refinement::kPdfSelfCompensation), truth_m, 5e-3);
  EXPECT_NEAR(depth_with(Refinement::kSelfCompensation), truth_m + 1.0, 5e-3)
      << "the plain matrix (identity) leaves the delay in";
}

TEST(Pipeline, RejectsConfigurationsItCannotRun) {
  PipelineConfig config;
  config.max_paths = 11;  // 16 frequencies allow 10
  auto too_many = Pipeline::Create(config, nullptr);
  ASSERT_FALSE(too_many.ok());
  EXPECT_NE(too_many.status().message().find("max_paths"), std::string::npos);

  config.max_paths = 2;
  config.method = Method::kBaseline;
  EXPECT_FALSE(Pipeline::Create(config, nullptr).ok());

  config.method = Method::kMatrixPencil;
  config.refinements = {Refinement::kSelfCompensation};
  auto no_calibration = Pipeline::Create(config, nullptr);
  EXPECT_EQ(no_calibration.status().code(), StatusCode::kFailedPrecondition);

  auto empty = std::make_shared<CalibrationData>();
  empty->id = "empty";
  auto missing = Pipeline::Create(config, empty);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("compensation"), std::string::npos);

  auto wrong_plan = std::make_shared<CalibrationData>();
  wrong_plan->plan = *FrequencyPlan::FirstHarmonics(8);
  wrong_plan->compensation = PhasorMatrix::Identity(8, 8);
  EXPECT_FALSE(Pipeline::Create(config, wrong_plan).ok());

  auto singular = std::make_shared<CalibrationData>();
  singular->irf_gains = PhasorVector::Zero(16);
  config.refinements = {Refinement::kIrf};
  EXPECT_FALSE(Pipeline::Create(config, singular).ok());

  config.refinements = {};
  config.tile = *MosaicTile::Create(2, 2, {1, 2, 3, 4});
  EXPECT_FALSE(Pipeline::Create(config, nullptr).ok());
}

TEST(Pipeline, MalformedFrameIsAnErrorAndLeavesTheOutputAlone) {
  PipelineConfig config;
  auto pipeline = std::move(*Pipeline::Create(config, nullptr));
  std::vector<float> samples(4 * 4 * 4, NAN);
  DepthMaps maps;
  maps.rows = 42;
  const Status s =
      pipeline->Run({4, 4, SampleLayout::kFourTap, samples}, nullptr, &maps);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(maps.rows, 42);
}

// Every path through Run (the fused batch kernel, its per-block Cadzow, the
// per-pixel path of the other methods) checks the cancellation first.
TEST(Pipeline, CancelledFrameReturnsCancelledAndLeavesTheOutputAlone) {
  Cancellation cancelled;
  cancelled.Cancel();
  WorkerPool two(2);
  for (const Method method :
       {Method::kMatrixPencil, Method::kIdft, Method::kBaseline}) {
    for (const bool cadzow : {false, true}) {
      PipelineConfig config;
      config.method = method;
      if (cadzow) config.refinements = {Refinement::kCadzow};
      auto pipeline = Pipeline::Create(config, nullptr);
      ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
      std::vector<float> samples = Frame(config, 2, 3, [](int) {
        return std::vector<testing::Path>{{4.0, 1.0}};
      });
      for (WorkerPool* pool : {static_cast<WorkerPool*>(nullptr), &two}) {
        DepthMaps maps;
        maps.rows = 42;
        const Status s =
            (*pipeline)->Run({8, 12, SampleLayout::kFourTap, samples},
                             pool,
                             &maps,
                             nullptr,
                             &cancelled);
        EXPECT_EQ(s.code(), StatusCode::kCancelled)
            << MethodName(method) << (cadzow ? " + cadzow" : "");
        EXPECT_EQ(maps.rows, 42);
      }
      DepthMaps maps;
      const Cancellation untouched;
      EXPECT_TRUE((*pipeline)
                      ->Run({8, 12, SampleLayout::kFourTap, samples},
                            nullptr,
                            &maps,
                            nullptr,
                            &untouched)
                      .ok());
      EXPECT_EQ(maps.rows, 2);
    }
  }
}

// A frame that would take 0.67 s on two threads (Cadzow at 300 iterations
// on 4,096 macro-pixels) stops once another thread cancels it.
TEST(Pipeline, CancelStopsAFrameThatIsRunning) {
  PipelineConfig config;
  config.refinements = {Refinement::kCadzow};
  config.cadzow_iterations = 300;
  auto pipeline = Pipeline::Create(config, nullptr);
  ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
  const int mrows = 64, mcols = 64;
  std::vector<float> samples = Frame(config, mrows, mcols, [](int p) {
    return std::vector<testing::Path>{{1.0 + 0.001 * p, 1.0}};
  });
  Cancellation cancellation;
  WorkerPool pool(2);
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    cancellation.Cancel();
  });
  DepthMaps maps;
  const auto start = std::chrono::steady_clock::now();
  const Status s =
      (*pipeline)->Run({mrows * 4, mcols * 4, SampleLayout::kFourTap, samples},
                       &pool,
                       &maps,
                       nullptr,
                       &cancellation);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  canceller.join();
  EXPECT_EQ(s.code(), StatusCode::kCancelled) << s.ToString();
  EXPECT_EQ(maps.rows, 0);
  std::printf("cancelled after %.3f s (cancel at 0.050 s)\n", seconds);
}

TEST(Pipeline, PolishingLowersTheNoisyDepthError) {
  // 256 macro-pixels with two paths (1/4 amplitude), complex white noise at
  // 30 dB per coefficient; RMSE of the pencil alone vs pencil + polish.
  PipelineConfig config;
  config.max_paths = 2;
  PipelineConfig polished = config;
  polished.refinements = {Refinement::kPolish};
  auto plain = std::move(*Pipeline::Create(config, nullptr));
  auto refined = Pipeline::Create(polished, nullptr);
  ASSERT_TRUE(refined.ok()) << refined.status().ToString();
  const int pixels = 256;
  PhasorCube cube{16, 16, PhasorMatrix(16, pixels)};
  std::mt19937_64 rng(5);
  std::vector<std::vector<testing::Path>> truth;
  for (int i = 0; i < pixels; ++i) {
    truth.push_back({{1.0 + 0.02 * i, 1.0}, {20.0 - 0.02 * i, 0.25}});
    PhasorVector x = testing::IdealPhasors(config.plan, truth.back());
    testing::AddNoise(std::pow(10.0, -30.0 / 20.0), rng, &x);
    cube.data.col(i) = x;
  }
  auto rmse = [&](const Pipeline& p) {
    DepthMaps maps;
    EXPECT_TRUE(p.RunOnCube(cube, nullptr, &maps).ok());
    double sum = 0;
    for (int i = 0; i < pixels; ++i) {
      for (int k = 0; k < 2; ++k) {
        const double e =
            maps.depth_m[k * maps.plane_size() + i] - truth[i][k].depth_m;
        sum += e * e;
      }
    }
    return std::sqrt(sum / (2 * pixels));
  };
  const double before = rmse(*plain);
  const double after = rmse(**refined);
  EXPECT_LT(after, 0.8 * before)
      << "pencil " << before << " m, polished " << after;
}

TEST(Pipeline, PolishMustBeLastAndNeedsNoCalibration) {
  PipelineConfig config;
  config.refinements = {Refinement::kPolish, Refinement::kCadzow};
  auto wrong = Pipeline::Create(config, nullptr);
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.status().message().find("last"), std::string::npos);
  config.refinements = {Refinement::kCadzow, Refinement::kPolish};
  EXPECT_TRUE(Pipeline::Create(config, nullptr).ok());
  EXPECT_FALSE(RefinementNeedsCalibration(Refinement::kPolish));
  EXPECT_TRUE(RefinementNeedsCalibration(Refinement::kSelfCompensation));
}

TEST(Names, RoundTrip) {
  for (Method m : {Method::kBaseline, Method::kIdft, Method::kMatrixPencil}) {
    EXPECT_EQ(*ParseMethod(MethodName(m)), m);
  }
  for (Refinement r : {Refinement::kIrf,
                       Refinement::kSelfCompensation,
                       Refinement::kPdfSelfCompensation,
                       Refinement::kCadzow,
                       Refinement::kPolish}) {
    EXPECT_EQ(*ParseRefinement(RefinementName(r)), r);
  }
  EXPECT_FALSE(ParseMethod("music").ok());
  EXPECT_FALSE(ParseRefinement("magic").ok());
}

TEST(PathCount, RuleOnSingularValues) {
  const std::vector<double> sv = {10.0, 3.0, 0.6, 0.01};
  EXPECT_EQ(EstimatePathCount(sv, 8, 0.05), 3);
  EXPECT_EQ(EstimatePathCount(sv, 2, 0.05), 2);
  EXPECT_EQ(EstimatePathCount(sv, 8, 0.5), 1);
  EXPECT_EQ(EstimatePathCount(std::vector<double>{0.0, 0.0}, 8), 0);
}

}  // namespace
}  // namespace tof
