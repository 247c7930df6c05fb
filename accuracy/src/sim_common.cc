#include "sim_common.h"

#include <cmath>
#include <numeric>

#include "tof/crlb.h"

namespace tof::accuracy::internal {

std::vector<double> Spaced(double lo, double hi, int n) {
  std::vector<double> v(n);
  for (int i = 0; i < n; ++i) v[i] = lo + (hi - lo) * i / n;
  return v;
}

StatusOr<EvalResult> Evaluate(
    const SimBench& bench,
    const std::vector<EvalSpec>& specs,
    const std::vector<std::vector<sim::ScenePath>>& pixels,
    int frames,
    std::uint64_t seed) {
  if (frames < 1) return InvalidArgument("frames must be >= 1");
  EvalResult result;
  result.stats.resize(specs.size());
  result.estimate_s.assign(specs.size(), 0.0);
  result.refine_s.assign(specs.size(), 0.0);
  const int count = static_cast<int>(pixels.size());

  // Noise level from two realisations of the first frame's scene.
  auto a = bench.RenderPixels(pixels, seed * 1000 + 999);
  if (!a.ok()) return a.status();
  auto b = bench.RenderPixels(pixels, seed * 1000 + 998);
  if (!b.ok()) return b.status();
  result.noise_variance = bench.NoiseVariance(*a, *b);

  // CRLB per (spec frequency count, pixel).
  std::vector<std::vector<std::vector<double>>> bounds(specs.size());
  for (std::size_t s = 0; s < specs.size(); ++s) {
    auto plan = FrequencyPlan::FirstHarmonics(specs[s].frequencies);
    if (!plan.ok()) return plan.status();
    bounds[s].resize(count);
    for (int i = 0; i < count; ++i) {
      std::vector<double> d, amp;
      for (const auto& p : pixels[i]) {
        d.push_back(p.depth_m);
        amp.push_back(p.amplitude);
      }
      auto bound = DepthCramerRaoBound(*plan, d, amp, result.noise_variance);
      bounds[s][i] =
          bound.ok() ? *bound : std::vector<double>(d.size(), std::nan(""));
    }
    std::size_t max_truth = 0;
    for (const auto& p : pixels) max_truth = std::max(max_truth, p.size());
    result.stats[s].resize(max_truth);
  }

  const CalibrationData& full = *bench.calibration();
  for (int f = 0; f < frames; ++f) {
    auto cube = bench.RenderPixels(pixels, seed * 1000 + f);
    if (!cube.ok()) return cube.status();
    for (std::size_t s = 0; s < specs.size(); ++s) {
      const EvalSpec& spec = specs[s];
      const int n = spec.frequencies;
      const bool subset = n != full.plan.size();
      const CalibrationData sub = subset ? FirstFrequencies(full, n) : full;
      const PhasorCube input = subset ? FirstFrequencies(*cube, n) : *cube;
      auto run = RunMethod(spec.method, sub.plan, sub, input, spec.max_paths);
      if (!run.ok()) return run.status();
      result.estimate_s[s] += run->estimate_s + run->polish_s;
      result.refine_s[s] += run->refine_s;
      const double range = sub.plan.unambiguous_range_m();
      for (int i = 0; i < count; ++i) {
        std::vector<double> truth, amps;
        bool inside = true;
        for (const auto& p : pixels[i]) {
          truth.push_back(p.depth_m);
          amps.push_back(p.amplitude);
          inside = inside && p.depth_m < spec.max_truth_depth_m;
        }
        if (!inside) continue;
        const std::vector<double> errors =
            MatchPaths(run->paths[i], truth, range, amps);
        for (std::size_t k = 0; k < truth.size(); ++k) {
          result.stats[s][k].Add(errors[k]);
          result.stats[s][k].AddBound(bounds[s][i][k]);
        }
      }
    }
  }
  result.pixel_evaluations = static_cast<long long>(count) * frames;
  return result;
}

}  // namespace tof::accuracy::internal
