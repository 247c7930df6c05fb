// Macro-pixels per second of every depth-retrieval method, one core.
// Every benchmark reports items_per_second = macro-pixels/s; inputs are
// pre-generated noisy P-path phasors (bench_inputs.h), results are consumed
// with benchmark::DoNotOptimize.
//
//   BM_Baseline<P, N>                  baseline four-bucket (P = 1 only)
//   BM_Idft<lambda, P, N[, 1]>         IDFT, super-resolution lambda (1: the
//                                      full-grid reference)
//   BM_MatrixPencilReference<P, N>     reference SVD matrix pencil
//   BM_MatrixPencil<P, N>              fast matrix pencil, batch entry point
//   BM_MatrixPencilPerPixel<P, N>      fast matrix pencil, Estimate() per pixel
//   BM_MatrixPencilOnePathData<P, N>   fast, P asked for on one-path data
//   BM_PolishReference<P, N>           PolishPaths per pixel, default options
//   BM_Polish<P, N>                    PolishBatch, default options
//
// Run: build-*/bench/tof-bench-estimators [--benchmark_filter=...]
// The fast kernel's instruction set is printed in the context
// (TOF_FAST_MP_ISA=generic|avx2 caps it).

#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "bench_inputs.h"
#include "tof/baseline_estimator.h"
#include "tof/fast_matrix_pencil.h"
#include "tof/fast_polish.h"
#include "tof/idft_estimator.h"
#include "tof/matrix_pencil.h"

namespace tof::bench {
namespace {

constexpr int kFastMpBatchLanes = 8;  // pixels per kernel batch

FrequencyPlan Plan(int n) { return *FrequencyPlan::FirstHarmonics(n); }

// Runs `estimator` over `pixels` pre-generated pixels per iteration.
void RunPerPixel(benchmark::State& state,
                 const Estimator& estimator,
                 const FrequencyPlan& plan,
                 int paths,
                 int pixels) {
  const PhasorMatrix x = NoisyPhasors(plan, paths, pixels);
  PixelPaths out;
  for (auto _ : state) {
    for (int p = 0; p < pixels; ++p) {
      if (!estimator.Estimate(x.col(p), paths, &out).ok()) {
        state.SkipWithError("Estimate failed");
        return;
      }
      benchmark::DoNotOptimize(out);
    }
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * pixels);
}

template <int P, int N>
void BM_Baseline(benchmark::State& state) {
  const FrequencyPlan plan = Plan(N);
  auto estimator = MakeBaselineEstimator(plan);
  RunPerPixel(state, **estimator, plan, P, 4096);
}

// FullGrid = 1: every grid point evaluated (the reference of the default
// coarse-to-fine search, same peaks).
template <int Lambda, int P, int N, int FullGrid = 0>
void BM_Idft(benchmark::State& state) {
  const FrequencyPlan plan = Plan(N);
  IdftOptions options;
  options.lambda = Lambda;
  options.min_separation_m = 1.0;
  options.full_grid = FullGrid != 0;
  auto estimator = MakeIdftEstimator(plan, options);
  if (!estimator.ok() || (*estimator)->max_supported_paths() < P) {
    state.SkipWithError("P not supported");
    return;
  }
  RunPerPixel(state, **estimator, plan, P, Lambda >= 1000 ? 64 : 512);
}

template <int P, int N>
void BM_MatrixPencilReference(benchmark::State& state) {
  const FrequencyPlan plan = Plan(N);
  auto estimator = MakeMatrixPencilEstimator(plan);
  if ((*estimator)->max_supported_paths() < P) {
    state.SkipWithError("P > floor(2N/3)");
    return;
  }
  RunPerPixel(state, **estimator, plan, P, 512);
}

template <int P, int N>
void BM_MatrixPencilPerPixel(benchmark::State& state) {
  const FrequencyPlan plan = Plan(N);
  auto estimator = MakeFastMatrixPencilEstimator(plan);
  if ((*estimator)->max_supported_paths() < P) {
    state.SkipWithError("P > floor(2N/3)");
    return;
  }
  state.SetLabel(std::string((*estimator)->kernel_isa()));
  RunPerPixel(state, **estimator, plan, P, 4096);
}

// Fast batch estimator asked for P paths on data with `true_paths` paths.
template <int P, int N>
void RunFastBatch(benchmark::State& state, int true_paths) {
  const FrequencyPlan plan = Plan(N);
  auto estimator = MakeFastMatrixPencilEstimator(plan);
  if ((*estimator)->max_supported_paths() < P) {
    state.SkipWithError("P > floor(2N/3)");
    return;
  }
  state.SetLabel(std::string((*estimator)->kernel_isa()));
  constexpr int kPixels = 4096;
  const PhasorMatrix x = NoisyPhasors(plan, true_paths, kPixels);
  std::vector<PixelPaths> out(kPixels);
  for (auto _ : state) {
    if (!(*estimator)->EstimateBatch(x, P, out).ok()) {
      state.SkipWithError("EstimateBatch failed");
      return;
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kPixels);
  const FastMatrixPencilStats stats = (*estimator)->stats();
  state.counters["reference_fraction"] =
      static_cast<double>(stats.reference_pixels) / stats.pixels;
  state.counters["jacobi_fraction"] =
      static_cast<double>(stats.exact_eigensolver_batches) * kFastMpBatchLanes /
      stats.pixels;
}

template <int P, int N>
void BM_MatrixPencil(benchmark::State& state) {
  RunFastBatch<P, N>(state, P);
}

// The common case in real scenes: one path, P asked for (the P - 1 extra
// dimensions are noise, so the subspace iteration sees clustered
// eigenvalues and the exact Jacobi solver runs).
template <int P, int N>
void BM_MatrixPencilOnePathData(benchmark::State& state) {
  RunFastBatch<P, N>(state, 1);
}

template <int P, int N>
void BM_MatrixPencilReferenceOnePathData(benchmark::State& state) {
  const FrequencyPlan plan = Plan(N);
  auto estimator = MakeMatrixPencilEstimator(plan);
  const PhasorMatrix x = NoisyPhasors(plan, 1, 512);
  PixelPaths out;
  for (auto _ : state) {
    for (int p = 0; p < x.cols(); ++p) {
      if (!(*estimator)->Estimate(x.col(p), P, &out).ok()) {
        state.SkipWithError("Estimate failed");
        return;
      }
      benchmark::DoNotOptimize(out);
    }
  }
  state.SetItemsProcessed(state.iterations() * x.cols());
}

// Polishing of the reference pencil's paths (computed once, outside the
// timing) with the default options (real amplitudes, 1 residual restart);
// each iteration restores the starts, then polishes every pixel.
template <int P, int N>
void RunPolish(benchmark::State& state, bool batch, int pixels) {
  const FrequencyPlan plan = Plan(N);
  auto pencil = MakeMatrixPencilEstimator(plan);
  const PhasorMatrix x = NoisyPhasors(plan, P, pixels);
  std::vector<PixelPaths> start(pixels);
  for (int p = 0; p < pixels; ++p) {
    if (!(*pencil)->Estimate(x.col(p), P, &start[p]).ok()) {
      state.SkipWithError("Estimate failed");
      return;
    }
  }
  const PolishOptions options;
  std::vector<PixelPaths> out(pixels);
  for (auto _ : state) {
    out = start;
    if (batch) {
      if (!PolishBatch(plan, x, options, out).ok()) {
        state.SkipWithError("PolishBatch failed");
        return;
      }
    } else {
      for (int p = 0; p < pixels; ++p) {
        if (!PolishPaths(plan, x.col(p), options, &out[p]).ok()) {
          state.SkipWithError("PolishPaths failed");
          return;
        }
      }
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * pixels);
  if (batch) state.SetLabel(std::string(PolishBatchKernelIsa()));
}

template <int P, int N>
void BM_PolishReference(benchmark::State& state) {
  RunPolish<P, N>(state, false, 256);
}

template <int P, int N>
void BM_Polish(benchmark::State& state) {
  RunPolish<P, N>(state, true, 4096);
}

#define TOF_BENCH_SIZES(bm)      \
  BENCHMARK_TEMPLATE(bm, 1, 4);  \
  BENCHMARK_TEMPLATE(bm, 2, 4);  \
  BENCHMARK_TEMPLATE(bm, 1, 8);  \
  BENCHMARK_TEMPLATE(bm, 2, 8);  \
  BENCHMARK_TEMPLATE(bm, 3, 8);  \
  BENCHMARK_TEMPLATE(bm, 1, 16); \
  BENCHMARK_TEMPLATE(bm, 2, 16); \
  BENCHMARK_TEMPLATE(bm, 3, 16)

BENCHMARK_TEMPLATE(BM_Baseline, 1, 4);
BENCHMARK_TEMPLATE(BM_Baseline, 1, 8);
BENCHMARK_TEMPLATE(BM_Baseline, 1, 16);

#define TOF_BENCH_IDFT(lambda)                \
  BENCHMARK_TEMPLATE(BM_Idft, lambda, 1, 4);  \
  BENCHMARK_TEMPLATE(BM_Idft, lambda, 2, 4);  \
  BENCHMARK_TEMPLATE(BM_Idft, lambda, 3, 4);  \
  BENCHMARK_TEMPLATE(BM_Idft, lambda, 1, 8);  \
  BENCHMARK_TEMPLATE(BM_Idft, lambda, 2, 8);  \
  BENCHMARK_TEMPLATE(BM_Idft, lambda, 3, 8);  \
  BENCHMARK_TEMPLATE(BM_Idft, lambda, 1, 16); \
  BENCHMARK_TEMPLATE(BM_Idft, lambda, 2, 16); \
  BENCHMARK_TEMPLATE(BM_Idft, lambda, 3, 16)
TOF_BENCH_IDFT(100);
TOF_BENCH_IDFT(1000);
BENCHMARK_TEMPLATE(BM_Idft, 100, 3, 16, 1);
BENCHMARK_TEMPLATE(BM_Idft, 1000, 1, 16, 1);
BENCHMARK_TEMPLATE(BM_Idft, 1000, 3, 16, 1);

// P = 3 needs N >= 5 (P <= floor(2N/3)), so N = 4 stops at P = 2.
TOF_BENCH_SIZES(BM_MatrixPencilReference);
TOF_BENCH_SIZES(BM_MatrixPencil);
TOF_BENCH_SIZES(BM_MatrixPencilPerPixel);
BENCHMARK_TEMPLATE(BM_MatrixPencilOnePathData, 2, 16);
BENCHMARK_TEMPLATE(BM_MatrixPencilOnePathData, 3, 16);
BENCHMARK_TEMPLATE(BM_MatrixPencilReferenceOnePathData, 3, 16);
BENCHMARK_TEMPLATE(BM_PolishReference, 1, 16);
BENCHMARK_TEMPLATE(BM_PolishReference, 2, 16);
BENCHMARK_TEMPLATE(BM_PolishReference, 3, 16);
BENCHMARK_TEMPLATE(BM_Polish, 1, 16);
BENCHMARK_TEMPLATE(BM_Polish, 2, 16);
BENCHMARK_TEMPLATE(BM_Polish, 3, 16);

}  // namespace
}  // namespace tof::bench

BENCHMARK_MAIN();
