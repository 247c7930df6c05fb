// Simulator throughput: the clean render of a scene (once per scene) and the
// per-frame noise/ADC pass (what a load generator pays per frame), for
// sensors up to 1024 x 1024 subpixels. Items are subpixels.

#include <benchmark/benchmark.h>

#include "tof/sim/builtin_scenes.h"
#include "tof/sim/calibration_sweep.h"
#include "tof/sim/sensor_model.h"

namespace tof::sim {
namespace {

SensorModel Model(int size, const NoiseConfig& noise) {
  SensorConfig config;
  config.rows = size;
  config.cols = size;
  auto corr =
      CorrelationModel::DefaultDistorted(config.plan, config.pulse_width_s);
  return SensorModel::Create(config, *corr, noise).value();
}

Scene SceneFor(const std::string& name, int size) {
  SceneOptions o;
  o.macro_rows = size / 4;
  o.macro_cols = size / 4;
  return MakeBuiltinScene(name, o).value();
}

void BM_RenderClean(benchmark::State& state, const std::string& scene_name) {
  const int size = static_cast<int>(state.range(0));
  const SensorModel model = Model(size, NoiseConfig{});
  const Scene scene = SceneFor(scene_name, size);
  WorkerPool pool(state.range(1) ? 0 : 1);
  for (auto _ : state) {
    auto clean = model.RenderClean(scene, state.range(1) ? &pool : nullptr);
    benchmark::DoNotOptimize(clean->electrons.data());
  }
  state.SetItemsProcessed(state.iterations() * size * size);
}
BENCHMARK_CAPTURE(BM_RenderClean, three_bounce, std::string("three-bounce"))
    ->Args({128, 0})
    ->Args({1024, 0})
    ->Args({1024, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderClean, corner, std::string("corner"))
    ->Args({128, 0})
    ->Args({512, 1})
    ->Unit(benchmark::kMillisecond);

// Per-frame cost: shot + read noise, full well, 12-bit ADC (range(1) = use
// all cores), or the target-SNR Gaussian (range(2)).
void BM_FinishFrame(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const SensorModel model = Model(
      size, state.range(2) ? NoiseConfig::TargetSnr(30.0) : NoiseConfig{});
  const Scene scene = SceneFor("two-bounce", size);
  WorkerPool pool(0);
  WorkerPool* p = state.range(1) ? &pool : nullptr;
  auto clean = model.RenderClean(scene, p);
  std::vector<float> samples;
  std::uint64_t frame = 0;
  for (auto _ : state) {
    (void)model.Finish(*clean, frame++, &samples, p);
    benchmark::DoNotOptimize(samples.data());
  }
  state.SetItemsProcessed(state.iterations() * size * size);
}
BENCHMARK(BM_FinishFrame)
    ->Args({128, 0, 0})
    ->Args({1024, 0, 0})
    ->Args({1024, 1, 0})
    ->Args({1024, 1, 1})
    ->Unit(benchmark::kMillisecond);

void BM_Sweep201(benchmark::State& state) {
  const SensorModel model = Model(16, NoiseConfig{});
  for (auto _ : state) {
    auto sweep = SimulateSweep(model, SweepOptions{});
    benchmark::DoNotOptimize(sweep->measured.data());
  }
}
BENCHMARK(BM_Sweep201)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace tof::sim

BENCHMARK_MAIN();
