// Fig. 12: mean absolute error versus compute time.

#include <cmath>
#include <string>

#include "sim_common.h"
#include "tof/accuracy/sim_experiments.h"

namespace tof::accuracy {

StatusOr<ExperimentResult> RunTiming(const SimBench& bench,
                                     const TimingOptions& options) {
  if (options.positions < 1 || options.lambdas.empty()) {
    return InvalidArgument("timing: positions must be >= 1 and lambdas given");
  }
  using R = Refinement;
  const double range = bench.plan().unambiguous_range_m();
  std::vector<internal::EvalSpec> specs;
  for (double lambda : options.lambdas) {
    specs.push_back({{"IDFT", Method::kIdft, {R::kIrf}, false, lambda}, 16, 1});
  }
  specs.push_back({{"MP", Method::kMatrixPencil, {R::kIrf}, false, 0}, 16, 1});
  specs.push_back(
      {{"MP+polish", Method::kMatrixPencil, {R::kIrf}, true, 0}, 16, 1});
  // What the service runs: the same estimators in the batch kernels.
  specs.push_back({{"MP batched",
                    Method::kMatrixPencil,
                    {R::kIrf},
                    false,
                    0,
                    /*batched=*/true},
                   16,
                   1});
  specs.push_back({{"MP+polish batched",
                    Method::kMatrixPencil,
                    {R::kIrf},
                    true,
                    0,
                    /*batched=*/true},
                   16,
                   1});

  Table table;
  table.name = "fig12_timing";
  table.title = "MAE (cm) and compute time per pixel (us), single thread";
  table.columns = {
      "paths", "method", "lambda", "time us", "MAE 1st cm", "MAE 2nd cm"};
  for (int paths : {1, 2}) {
    std::vector<std::vector<sim::ScenePath>> pixels;
    if (paths == 1) {
      for (double d : internal::Spaced(0.0, range, options.positions)) {
        pixels.push_back({{d, 1.0}});
      }
    } else {
      for (double d : internal::Spaced(3.0, 35.0, options.positions)) {
        pixels.push_back({{1.0, 1.0}, {d, 0.25}});
      }
    }
    std::vector<internal::EvalSpec> case_specs = specs;
    for (auto& s : case_specs) s.max_paths = paths;
    auto eval = internal::Evaluate(
        bench, case_specs, pixels, options.frames, options.seed + paths);
    if (!eval.ok()) return eval.status();
    for (std::size_t s = 0; s < case_specs.size(); ++s) {
      const auto& m = case_specs[s].method;
      const double us = 1e6 * eval->estimate_s[s] /
                        static_cast<double>(eval->pixel_evaluations);
      table.AddRow({std::to_string(paths),
                    m.label,
                    m.method == Method::kIdft ? Fmt(m.idft_lambda, 0) : "-",
                    Fmt(us, 2),
                    Fmt(100 * eval->stats[s][0].mae()),
                    paths == 2 ? Fmt(100 * eval->stats[s][1].mae()) : "-"});
    }
  }

  ExperimentResult result;
  result.name = "timing";
  result.heading = "Fig. 12: MAE versus compute time";
  result.intro =
      "Simulated sensor with harmonic distortion and noise, IRF calibrated, "
      "16 frequencies. One path: " +
      std::to_string(options.positions) +
      " targets over the range; two paths: 1 m (a = 1) and a second (1/4) "
      "over [3, 35) m. MP and MP+polish are the reference implementations, "
      "pixel by pixel (the paper's algorithms as written); 'batched' are the "
      "same estimators in the batch kernels the service runs "
      "(docs/performance.md). Time = estimator (+ polish) wall time per "
      "pixel on one thread of this machine, averaged over " +
      std::to_string(options.frames) +
      " frames (machine-dependent; the ordering is what carries over). "
      "Plot: `accuracy-timing.png`.";
  result.tables.push_back(std::move(table));
  return result;
}

}  // namespace tof::accuracy
