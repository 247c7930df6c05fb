// Table V metric: percentile-group MAE on a diffuse-MPI scene.

#include <cmath>
#include <string>

#include "tof/accuracy/error_stats.h"
#include "tof/accuracy/method_chain.h"
#include "tof/accuracy/sim_experiments.h"
#include "tof/sim/builtin_scenes.h"

namespace tof::accuracy {

StatusOr<ExperimentResult> RunPercentile(const SimBench& bench,
                                         const PercentileOptions& options) {
  if (options.max_paths < 1 || !(options.max_depth_m > 0)) {
    return InvalidArgument("percentile: max_paths >= 1 and max_depth_m > 0");
  }
  StatusOr<sim::Scene> scene = InvalidArgument("no scene");
  if (options.transient_npy.empty()) {
    sim::SceneOptions scene_options;
    scene_options.macro_rows = options.macro_rows;
    scene_options.macro_cols = options.macro_cols;
    scene = sim::MakeBuiltinScene("corner", scene_options);
  } else {
    scene = sim::LoadTransientScene(options.transient_npy,
                                    options.bin_width_s,
                                    0.0,
                                    options.transient_scale);
  }
  if (!scene.ok()) return scene.status();
  const sim::GroundTruth truth = scene->MakeGroundTruth();
  auto cube = bench.RenderScene(*scene, options.seed);
  if (!cube.ok()) return cube.status();

  using R = Refinement;
  const double lambda = options.idft_lambda;
  const std::vector<MethodSpec> methods = {
      {"Matrix Pencil", Method::kMatrixPencil, {R::kIrf}, false, 0},
      {"Matrix Pencil (SC+Cadzow)",
       Method::kMatrixPencil,
       {R::kSelfCompensation, R::kCadzow},
       false,
       0},
      {"IDFT", Method::kIdft, {R::kIrf}, false, lambda},
      {"IDFT (SC+Cadzow)",
       Method::kIdft,
       {R::kSelfCompensation, R::kCadzow},
       false,
       lambda},
      {"Matrix Pencil (SC+polish)",
       Method::kMatrixPencil,
       {R::kSelfCompensation},
       true,
       0},
      {"Baseline", Method::kBaseline, {R::kIrf}, false, 0},
  };
  const std::vector<std::vector<double>> paper = {{9.92, 40.94, 54.03, 75.98},
                                                  {7.87, 37.90, 50.99, 70.14},
                                                  {11.76, 33.35, 47.63, 79.17},
                                                  {9.72, 31.22, 45.97, 76.90}};
  const std::vector<double> edges = {0, 75, 85, 95, 99};
  const double range = bench.plan().unambiguous_range_m();

  int evaluated = 0;
  Table table;
  table.name = "table5_percentile";
  table.title = "Percentile MAE (mm) on scene '" + scene->name() +
                "'; ours (paper, hot-living / kitchen-2 of iToF2dToF)";
  table.columns = {"method", "0-75%", "75-85%", "85-95%", "95-99%", "MAE all"};
  for (std::size_t m = 0; m < methods.size(); ++m) {
    const int max_paths =
        methods[m].method == Method::kBaseline ? 1 : options.max_paths;
    auto run = RunMethod(
        methods[m], bench.plan(), *bench.calibration(), *cube, max_paths);
    if (!run.ok()) return run.status();
    std::vector<double> abs_errors;
    for (int i = 0; i < cube->pixel_count(); ++i) {
      const double t = truth.first_return_depth_m[i];
      if (!std::isfinite(t) || t > options.max_depth_m) continue;
      const PixelPaths& p = run->paths[i];
      if (p.count == 0) continue;
      int strongest = 0;
      for (int k = 1; k < p.count; ++k) {
        if (p.amplitude[k] > p.amplitude[strongest]) strongest = k;
      }
      abs_errors.push_back(
          std::abs(WrappedDepthError(p.depth_m[strongest], t, range)));
    }
    evaluated = static_cast<int>(abs_errors.size());
    double sum = 0.0;
    for (double e : abs_errors) sum += e;
    const auto groups = PercentileGroupMae(abs_errors, edges);
    std::vector<std::string> row{methods[m].label};
    for (std::size_t g = 0; g < groups.size(); ++g) {
      std::string cell = Fmt(1e3 * groups[g]);
      if (m < paper.size()) cell += " (" + Fmt(paper[m][g]) + ")";
      row.push_back(cell);
    }
    row.push_back(Fmt(1e3 * sum / std::max(1, evaluated)));
    table.AddRow(std::move(row));
  }

  ExperimentResult result;
  result.name = "percentile";
  result.heading = "Table V metric: percentile MAE under diffuse MPI";
  result.intro =
      "Scene '" + scene->name() + "' (" + std::to_string(scene->rows()) +
      " x " + std::to_string(scene->cols()) +
      " macro-pixels) rendered by the simulated sensor (harmonic distortion, "
      "noise), one frame (seed " +
      std::to_string(options.seed) +
      "). Truth: the first-return depth of each pixel; pixels with truth "
      "beyond " +
      Fmt(options.max_depth_m, 1) + " m are masked, as in [44]. " +
      std::to_string(evaluated) + " pixels evaluated. Each estimator fits " +
      std::to_string(options.max_paths) +
      " paths and reports the strongest; IDFT lambda = " + Fmt(lambda, 0) +
      ". Absolute errors sorted ascending, MAE within each percentile "
      "group; the top 1 % is left out (95-99 % is the last group). The "
      "paper's numbers come from two iToF2dToF scenes, which are not "
      "shipped; pass one with `--transient FILE.npy` to compare like with "
      "like.";
  result.tables.push_back(std::move(table));
  return result;
}

}  // namespace tof::accuracy
