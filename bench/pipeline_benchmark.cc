// Frame-level stages and the whole Pipeline::Run, on frames of
// S x S subpixels (S = 128: 1,024 macro-pixels; S = 1024: 65,536).
// items_per_second = macro-pixels/s; frames_per_second for frame benchmarks.
//
//   BM_Decode/S                     four-tap raw frame -> phasor cube
//   BM_DecodeCodes/S                the same from uint16 ADC codes
//   BM_SelfCompensation/S           C * cube (one matrix product per frame)
//   BM_Cadzow<P>                    Algorithm 1 per pixel (15 iterations)
//   BM_PipelineRun/S/threads/P      decode + SC + matrix pencil, worker pool
//                                   of `threads` (the caller thread helps)
//   BM_PipelineScene/S/threads/estimate/polish
//                                   the same on a simulated frame of the
//                                   three-bounce scene (sensor noise, the
//                                   default distorted response; SC from a
//                                   simulated sweep, as `tof-client calib
//                                   build` makes it), P = 3, path
//                                   count estimated (1) or fixed (0): weak
//                                   third paths, i.e. the clustered-eigenvalue
//                                   case real scenes are full of; polish 1
//                                   adds PolishBatch after the pencil
//
// Run: build-*/bench/tof-bench-pipeline [--benchmark_filter=...]

#include <benchmark/benchmark.h>

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "bench_inputs.h"
#include "tof/cadzow.h"
#include "tof/decode.h"
#include "tof/pipeline.h"
#include "tof/self_compensation.h"
#include "tof/sim/builtin_scenes.h"
#include "tof/sim/calibration_sweep.h"
#include "tof/sim/sensor_model.h"
#include "tof/worker_pool.h"

namespace tof::bench {
namespace {

constexpr int kTile = 4;

// An SC matrix as calibration yields it for a sensor close to the model:
// the identity plus a small perturbation (1e-3), so compensated data still
// follow the multipath model. Fixed seed.
PhasorMatrix NearIdentityCompensation(int n) {
  std::mt19937_64 rng(98);
  std::normal_distribution<double> g(0.0, 1e-3);
  PhasorMatrix c = PhasorMatrix::Identity(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) c(i, j) += Complex(g(rng), g(rng));
  }
  return c;
}

// A unitary N x N compensation (norm preserving, so repeated in-place
// application stays bounded), fixed seed.
PhasorMatrix UnitaryCompensation(int n) {
  std::mt19937_64 rng(99);
  std::normal_distribution<double> g(0.0, 1.0);
  PhasorMatrix a(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) a(i, j) = Complex(g(rng), g(rng));
  }
  a += 8.0 * PhasorMatrix::Identity(n, n);  // close to the identity, like SC
  return Eigen::HouseholderQR<PhasorMatrix>(a).householderQ() *
         PhasorMatrix::Identity(n, n);
}

struct Frame {
  int subpixels = 0;
  int macro = 0;
  std::vector<float> samples;
  RawFrameView view() const {
    return {subpixels, subpixels, SampleLayout::kFourTap, samples};
  }
};

Frame MakeFrame(int subpixels, int paths) {
  Frame f;
  f.subpixels = subpixels;
  f.macro = subpixels / kTile;
  const PhasorMatrix x =
      NoisyPhasors(FrequencyPlan::Default(), paths, f.macro * f.macro);
  f.samples = RawFrameFromPhasors(x, f.macro, f.macro);
  return f;
}

// The timed loop of the decode benchmarks: `view` (macro x macro
// macro-pixels) decoded into a phasor cube per iteration.
void RunDecode(benchmark::State& state, const RawFrameView& view, int macro) {
  const MosaicTile tile = MosaicTile::Default();
  const FrequencyPlan plan = FrequencyPlan::Default();
  for (auto _ : state) {
    StatusOr<PhasorCube> cube = Decode(view, tile, plan);
    benchmark::DoNotOptimize(cube->data.data());
  }
  state.SetItemsProcessed(state.iterations() * macro * macro);
  state.counters["frames_per_second"] =
      benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}

void BM_Decode(benchmark::State& state) {
  const Frame frame = MakeFrame(static_cast<int>(state.range(0)), 2);
  RunDecode(state, frame.view(), frame.macro);
}
BENCHMARK(BM_Decode)->Arg(128)->Arg(1024)->Unit(benchmark::kMillisecond);

// The same frame as uint16 ADC codes (the service's usual input): the
// samples offset and rounded into the code range; decode time does not
// depend on the values.
void BM_DecodeCodes(benchmark::State& state) {
  const Frame frame = MakeFrame(static_cast<int>(state.range(0)), 2);
  std::vector<std::uint16_t> codes(frame.samples.size());
  for (std::size_t i = 0; i < codes.size(); ++i) {
    codes[i] = static_cast<std::uint16_t>(
        std::clamp(std::lround(frame.samples[i]) + 2048L, 0L, 65535L));
  }
  RunDecode(
      state,
      {frame.subpixels, frame.subpixels, SampleLayout::kFourTap, {}, codes},
      frame.macro);
}
BENCHMARK(BM_DecodeCodes)->Arg(128)->Arg(1024)->Unit(benchmark::kMillisecond);

void BM_SelfCompensation(benchmark::State& state) {
  const int macro = static_cast<int>(state.range(0)) / kTile;
  const FrequencyPlan plan = FrequencyPlan::Default();
  PhasorCube cube{macro, macro, NoisyPhasors(plan, 2, macro * macro)};
  const PhasorMatrix c = UnitaryCompensation(plan.size());
  for (auto _ : state) {
    if (!ApplyCompensation(c, &cube).ok()) {
      state.SkipWithError("ApplyCompensation failed");
      return;
    }
    benchmark::DoNotOptimize(cube.data.data());
  }
  state.SetItemsProcessed(state.iterations() * macro * macro);
  state.counters["frames_per_second"] =
      benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SelfCompensation)
    ->Arg(128)
    ->Arg(1024)
    ->Unit(benchmark::kMillisecond);

template <int P>
void BM_Cadzow(benchmark::State& state) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  constexpr int kPixels = 256;
  const PhasorMatrix input = NoisyPhasors(plan, P, kPixels);
  PhasorMatrix x = input;
  const CadzowOptions options{15, P};
  for (auto _ : state) {
    x = input;
    for (int p = 0; p < kPixels; ++p) CadzowDenoise(options, x.col(p));
    benchmark::DoNotOptimize(x.data());
  }
  state.SetItemsProcessed(state.iterations() * kPixels);
}
BENCHMARK_TEMPLATE(BM_Cadzow, 1);
BENCHMARK_TEMPLATE(BM_Cadzow, 2);
BENCHMARK_TEMPLATE(BM_Cadzow, 3);

// SC with `calibration`'s matrix + matrix pencil (+ polishing).
StatusOr<std::unique_ptr<Pipeline>> MakeCompensatedPipeline(
    std::shared_ptr<const CalibrationData> calibration,
    int max_paths,
    const MatrixPencilOptions& pencil,
    bool polish) {
  PipelineConfig config;
  config.method = Method::kMatrixPencil;
  config.max_paths = max_paths;
  config.matrix_pencil = pencil;
  config.refinements = {Refinement::kSelfCompensation};
  if (polish) config.refinements.push_back(Refinement::kPolish);
  return Pipeline::Create(config, std::move(calibration));
}

// A near-identity SC matrix (calibration "bench").
std::shared_ptr<CalibrationData> NearIdentityCalibration() {
  auto calibration = std::make_shared<CalibrationData>();
  calibration->id = "bench";
  calibration->version = 1;
  calibration->compensation =
      NearIdentityCompensation(calibration->plan.size());
  return calibration;
}

// Decode + SC + matrix pencil on a pool of range(1) threads, P = range(2).
void BM_PipelineRun(benchmark::State& state) {
  const int subpixels = static_cast<int>(state.range(0));
  const unsigned threads = static_cast<unsigned>(state.range(1));
  const int paths = static_cast<int>(state.range(2));
  const Frame frame = MakeFrame(subpixels, paths);
  auto pipeline = MakeCompensatedPipeline(
      NearIdentityCalibration(), paths, MatrixPencilOptions{}, false);
  if (!pipeline.ok()) {
    state.SkipWithError(pipeline.status().ToString().c_str());
    return;
  }
  std::unique_ptr<WorkerPool> pool;
  if (threads > 0) pool = std::make_unique<WorkerPool>(threads);
  DepthMaps out;
  StageTimings timings;
  double decode_s = 0;
  double refine_s = 0;
  double estimate_s = 0;
  for (auto _ : state) {
    Status s = (*pipeline)->Run(frame.view(), pool.get(), &out, &timings);
    if (!s.ok()) {
      state.SkipWithError(s.ToString().c_str());
      return;
    }
    decode_s += timings.decode_s;
    refine_s += timings.refine_s;
    estimate_s += timings.estimate_s;
    benchmark::DoNotOptimize(out.depth_m.data());
  }
  const double n = static_cast<double>(state.iterations());
  state.SetItemsProcessed(state.iterations() * frame.macro * frame.macro);
  state.counters["frames_per_second"] =
      benchmark::Counter(n, benchmark::Counter::kIsRate);
  state.counters["decode_ms"] = 1e3 * decode_s / n;
  state.counters["refine_ms"] = 1e3 * refine_s / n;
  state.counters["estimate_ms"] = 1e3 * estimate_s / n;
}
// threads = 0: the calling thread alone; 1: one pool thread + the caller
// (two cores busy).
BENCHMARK(BM_PipelineRun)
    ->ArgNames({"S", "threads", "P"})
    ->Args({128, 0, 3})
    ->Args({128, 1, 3})
    ->Args({1024, 0, 3})
    ->Args({1024, 1, 3})
    ->Args({1024, 1, 1})
    ->Args({1024, 1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The sensor tof-loadgen and tof-client simulate by default: S x S
// subpixels, the default distorted correlation response, noise seed 1.
StatusOr<sim::SensorModel> SimulatedSensor(int subpixels) {
  sim::SensorConfig sensor_config;
  sensor_config.rows = subpixels;
  sensor_config.cols = subpixels;
  StatusOr<sim::CorrelationModel> correlation =
      sim::CorrelationModel::DefaultDistorted(sensor_config.plan,
                                              sensor_config.pulse_width_s);
  if (!correlation.ok()) return correlation.status();
  sim::NoiseConfig noise;
  noise.seed = 1;
  return sim::SensorModel::Create(
      sensor_config, std::move(*correlation), noise);
}

// One noisy frame of a built-in sensor-sim scene (as tof-loadgen sends).
StatusOr<sim::Frame> RenderScene(const std::string& scene_name, int subpixels) {
  StatusOr<sim::SensorModel> sensor = SimulatedSensor(subpixels);
  if (!sensor.ok()) return sensor.status();
  sim::SceneOptions scene_options;
  scene_options.macro_rows = sensor->config().macro_rows();
  scene_options.macro_cols = sensor->config().macro_cols();
  scene_options.base_frequency_hz = sensor->config().base_frequency_hz();
  StatusOr<sim::Scene> scene = sim::MakeBuiltinScene(scene_name, scene_options);
  if (!scene.ok()) return scene.status();
  return sensor->Render(*scene, 0);
}

// The SC calibration `tof-client calib build` gives the server: eq. 19 from
// a simulated delay sweep (201 delays over one period) of the same sensor
// response (the response does not depend on the sensor's size, so a small
// one is swept).
StatusOr<std::shared_ptr<CalibrationData>> SweptCalibration() {
  StatusOr<sim::SensorModel> sensor = SimulatedSensor(64);
  if (!sensor.ok()) return sensor.status();
  WorkerPool pool;
  StatusOr<sim::CalibrationSweep> sweep =
      sim::SimulateSweep(*sensor, sim::SweepOptions{}, &pool);
  if (!sweep.ok()) return sweep.status();
  auto calibration = std::make_shared<CalibrationData>();
  calibration->id = "bench-swept";
  calibration->version = 1;
  calibration->plan = sensor->config().plan;
  StatusOr<PhasorMatrix> compensation = BuildSelfCompensation(
      calibration->plan, sweep->measured, sweep->delays_s);
  if (!compensation.ok()) return compensation.status();
  calibration->compensation = std::move(*compensation);
  return calibration;
}

void BM_PipelineScene(benchmark::State& state) {
  const int subpixels = static_cast<int>(state.range(0));
  const unsigned threads = static_cast<unsigned>(state.range(1));
  StatusOr<sim::Frame> frame = RenderScene("three-bounce", subpixels);
  if (!frame.ok()) {
    state.SkipWithError(frame.status().ToString().c_str());
    return;
  }
  StatusOr<std::shared_ptr<CalibrationData>> calibration = SweptCalibration();
  if (!calibration.ok()) {
    state.SkipWithError(calibration.status().ToString().c_str());
    return;
  }
  MatrixPencilOptions pencil;
  pencil.estimate_path_count = state.range(2) != 0;
  auto pipeline =
      MakeCompensatedPipeline(*calibration, 3, pencil, state.range(3) != 0);
  if (!pipeline.ok()) {
    state.SkipWithError(pipeline.status().ToString().c_str());
    return;
  }
  std::unique_ptr<WorkerPool> pool;
  if (threads > 0) pool = std::make_unique<WorkerPool>(threads);
  DepthMaps out;
  for (auto _ : state) {
    Status s = (*pipeline)->Run(frame->view(), pool.get(), &out, nullptr);
    if (!s.ok()) {
      state.SkipWithError(s.ToString().c_str());
      return;
    }
    benchmark::DoNotOptimize(out.depth_m.data());
  }
  const std::int64_t macro = (subpixels / kTile) * (subpixels / kTile);
  state.SetItemsProcessed(state.iterations() * macro);
  state.counters["frames_per_second"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PipelineScene)
    ->ArgNames({"S", "threads", "estimate", "polish"})
    ->Args({128, 0, 1, 0})
    ->Args({128, 0, 0, 0})
    ->Args({128, 0, 1, 1})
    ->Args({1024, 0, 1, 0})
    ->Args({1024, 0, 0, 0})
    ->Args({1024, 0, 1, 1})
    ->Args({1024, 1, 1, 0})
    ->Args({1024, 1, 0, 0})
    ->Args({1024, 1, 1, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace tof::bench

BENCHMARK_MAIN();
