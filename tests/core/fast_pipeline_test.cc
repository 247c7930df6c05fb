// The pipeline's fused fast path (refinements applied per pixel block, linear
// refinements folded into one matrix applied inside the batch matrix pencil)
// against the straightforward chain: Decode -> ApplyIrfGains ->
// ApplyCompensation / CadzowDenoise over the whole cube -> the reference
// matrix pencil per pixel (-> PolishPaths). Tolerance: depths within 1e-4 m and
// amplitudes within 1e-4 relative (the maps are float32; the raw frame's
// float32 samples make the data slightly noisy, where both implementations
// agree to ~1e-6 m).

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "tof/cadzow.h"
#include "tof/decode.h"
#include "tof/irf_calibration.h"
#include "tof/matrix_pencil.h"
#include "tof/path_polish.h"
#include "tof/pipeline.h"
#include "tof/self_compensation.h"
#include "tof/units.h"
#include "tof/worker_pool.h"

namespace tof {
namespace {

constexpr int kTile = 4;

// A four-tap raw frame (default 4x4 tile) of mrows x mcols macro-pixels
// whose decode is `x` (one column per macro-pixel, row-major).
std::vector<float> RawFrame(const PhasorMatrix& x, int mrows, int mcols) {
  const int rows = mrows * kTile;
  const int cols = mcols * kTile;
  std::vector<float> samples(static_cast<std::size_t>(rows) * cols * 4);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const Complex v =
          x((r % kTile) * kTile + (c % kTile), (r / kTile) * mcols + c / kTile);
      float* s = &samples[(static_cast<std::size_t>(r) * cols + c) * 4];
      s[0] = 50.0f + static_cast<float>(v.real() / 2);
      s[1] = 50.0f - static_cast<float>(v.real() / 2);
      s[2] = 50.0f - static_cast<float>(v.imag() / 2);
      s[3] = 50.0f + static_cast<float>(v.imag() / 2);
    }
  }
  return samples;
}

// Two-path scenes with depths at least 5 m apart inside (1, 36) m.
PhasorMatrix Scenes(const FrequencyPlan& plan, int pixels, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> depth(1.0, 36.0);
  std::uniform_real_distribution<double> amplitude(0.4, 1.0);
  PhasorMatrix x = PhasorMatrix::Zero(plan.size(), pixels);
  for (int p = 0; p < pixels; ++p) {
    const double d0 = depth(rng);
    double d1 = depth(rng);
    while (std::abs(d1 - d0) < 5.0) d1 = depth(rng);
    for (double d : {d0, d1}) {
      const double a = amplitude(rng);
      for (int l = 0; l < plan.size(); ++l) {
        x(l, p) +=
            a * std::polar(1.0, -plan.angular_frequency(l) * DepthToDelay(d));
      }
    }
  }
  return x;
}

std::shared_ptr<CalibrationData> Calibration(const FrequencyPlan& plan) {
  std::mt19937_64 rng(23);
  std::normal_distribution<double> g(0.0, 1.0);
  auto calibration = std::make_shared<CalibrationData>();
  calibration->id = "test";
  calibration->version = 1;
  calibration->plan = plan;
  calibration->irf_gains.resize(plan.size());
  for (int l = 0; l < plan.size(); ++l) {
    calibration->irf_gains[l] = std::polar(1.0 + 0.1 * g(rng), 0.3 * g(rng));
  }
  calibration->compensation = PhasorMatrix::Identity(plan.size(), plan.size());
  for (int i = 0; i < plan.size(); ++i) {
    for (int j = 0; j < plan.size(); ++j) {
      calibration->compensation(i, j) += 0.01 * Complex(g(rng), g(rng));
    }
  }
  return calibration;
}

void ExpectPipelineMatchesReference(
    const std::vector<Refinement>& refinements) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  constexpr int kRows = 9;  // 9 x 11 macro-pixels: not a multiple of a block
  constexpr int kCols = 11;
  const PhasorMatrix x = Scenes(plan, kRows * kCols, 31);
  const std::vector<float> samples = RawFrame(x, kRows, kCols);
  const RawFrameView frame{
      kRows * kTile, kCols * kTile, SampleLayout::kFourTap, samples};
  auto calibration = Calibration(plan);

  PipelineConfig config;
  config.method = Method::kMatrixPencil;
  config.max_paths = 2;
  config.refinements = refinements;
  config.cadzow_iterations = 5;
  auto pipeline = Pipeline::Create(config, calibration);
  ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
  WorkerPool pool(2);
  DepthMaps maps;
  ASSERT_TRUE((*pipeline)->Run(frame, &pool, &maps).ok());

  // The straightforward chain.
  StatusOr<PhasorCube> cube = Decode(frame, config.tile, plan);
  ASSERT_TRUE(cube.ok());
  for (Refinement r : refinements) {
    if (r == Refinement::kIrf) {
      ASSERT_TRUE(ApplyIrfGains(calibration->irf_gains, &*cube).ok());
    } else if (r == Refinement::kSelfCompensation) {
      ASSERT_TRUE(ApplyCompensation(calibration->compensation, &*cube).ok());
    } else if (r == Refinement::kCadzow) {
      for (int i = 0; i < cube->pixel_count(); ++i) {
        CadzowDenoise({config.cadzow_iterations, config.max_paths},
                      cube->data.col(i));
      }
    }
  }
  const bool polish =
      !refinements.empty() && refinements.back() == Refinement::kPolish;
  auto reference = MakeMatrixPencilEstimator(plan);
  ASSERT_TRUE(reference.ok());
  const std::size_t plane = maps.plane_size();
  for (int i = 0; i < cube->pixel_count(); ++i) {
    PixelPaths r;
    ASSERT_TRUE((*reference)->Estimate(cube->data.col(i), 2, &r).ok());
    if (polish) {
      ASSERT_TRUE(PolishPaths(plan, cube->data.col(i), config.polish, &r).ok());
    }
    ASSERT_EQ(maps.path_count[i], r.count) << "pixel " << i;
    for (int k = 0; k < r.count; ++k) {
      EXPECT_NEAR(maps.depth_m[k * plane + i], r.depth_m[k], 1e-4)
          << "pixel " << i << " path " << k;
      EXPECT_NEAR(maps.amplitude[k * plane + i],
                  r.amplitude[k],
                  1e-4 * r.amplitude[k] + 1e-6)
          << "pixel " << i << " path " << k;
    }
    EXPECT_NEAR(maps.residual[i], r.residual, 1e-4) << "pixel " << i;
  }
}

TEST(FastPipeline, NoRefinementMatchesReference) {
  ExpectPipelineMatchesReference({});
}

TEST(FastPipeline, SelfCompensationFoldedIntoKernelMatchesReference) {
  ExpectPipelineMatchesReference({Refinement::kSelfCompensation});
}

TEST(FastPipeline, IrfThenSelfCompensationComposedMatchesReference) {
  ExpectPipelineMatchesReference(
      {Refinement::kIrf, Refinement::kSelfCompensation});
}

// The kernel hands its in-register product C x to the polisher.
TEST(FastPipeline, PolishAfterFoldedCompensationMatchesReference) {
  ExpectPipelineMatchesReference(
      {Refinement::kIrf, Refinement::kSelfCompensation, Refinement::kPolish});
}

TEST(FastPipeline, PolishWithoutCompensationMatchesReference) {
  ExpectPipelineMatchesReference({Refinement::kPolish});
}

TEST(FastPipeline, CadzowPerBlockMatchesReference) {
  ExpectPipelineMatchesReference({Refinement::kIrf, Refinement::kCadzow});
}

}  // namespace
}  // namespace tof
