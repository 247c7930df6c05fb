// Tables II and III: one, two and three paths under harmonic distortion.

#include <cmath>
#include <string>

#include "sim_common.h"
#include "tof/accuracy/sim_experiments.h"

namespace tof::accuracy {
namespace {

struct Case {
  std::string name;  // "one", "two", "three"
  int paths;
  std::vector<std::vector<sim::ScenePath>> pixels;
};

std::string WithPaper(double ours_cm, double paper_cm) {
  if (std::isnan(paper_cm)) return Fmt(ours_cm);
  return Fmt(ours_cm) + " (" + Fmt(paper_cm) + ")";
}

}  // namespace

StatusOr<ExperimentResult> RunMultipath(const SimBench& bench,
                                        const MultipathOptions& options) {
  if (options.one_path_positions < 1 || options.sweep_positions < 1) {
    return InvalidArgument("positions must be >= 1");
  }
  const double range = bench.plan().unambiguous_range_m();
  std::vector<Case> cases(3);
  cases[0] = {"one", 1, {}};
  for (double d : internal::Spaced(0.0, range, options.one_path_positions)) {
    cases[0].pixels.push_back({{d, 1.0}});
  }
  cases[1] = {"two", 2, {}};
  for (double d : internal::Spaced(3.0, 35.0, options.sweep_positions)) {
    cases[1].pixels.push_back({{1.0, 1.0}, {d, 0.25}});
  }
  cases[2] = {"three", 3, {}};
  for (double d : internal::Spaced(6.0, 15.0, options.sweep_positions)) {
    cases[2].pixels.push_back({{1.0, 1.0}, {4.0, 0.25}, {d, 0.0625}});
  }

  using R = Refinement;
  const double lambda = options.idft_lambda;
  // Column order of the tables below.
  const std::vector<MethodSpec> methods = {
      {"Baseline", Method::kBaseline, {R::kIrf}, false, 0},
      {"MP", Method::kMatrixPencil, {R::kIrf}, false, 0},
      {"IDFT", Method::kIdft, {R::kIrf}, false, lambda},
      {"MP SC", Method::kMatrixPencil, {R::kSelfCompensation}, false, 0},
      {"MP PDF", Method::kMatrixPencil, {R::kPdfSelfCompensation}, false, 0},
      {"MP SC+Cadzow",
       Method::kMatrixPencil,
       {R::kSelfCompensation, R::kCadzow},
       false,
       0},
      {"MP PDF+Cadzow",
       Method::kMatrixPencil,
       {R::kPdfSelfCompensation, R::kCadzow},
       false,
       0},
      {"MP+polish", Method::kMatrixPencil, {R::kIrf}, true, 0},
      {"MP SC+polish", Method::kMatrixPencil, {R::kSelfCompensation}, true, 0},
      {"IDFT SC", Method::kIdft, {R::kSelfCompensation}, false, lambda},
  };
  enum { kBase, kMp, kIdft, kSc, kPdf, kScCad, kPdfCad, kPol, kScPol, kIdftSc };

  // Paper numbers (cm), per row: one; two 1st, 2nd; three 1st, 2nd, 3rd.
  const double nan = std::nan("");
  const std::vector<double> p_base = {17.04, nan, nan, nan, nan, nan};
  const std::vector<double> p_mp2 = {1.39, 2.24, 15.31, 2.12, 17.92, 26.57};
  const std::vector<double> p_idft2 = {1.27, 2.74, 103.5, 1.93, 24.3, 35.45};
  const std::vector<std::vector<double>> p3 = {{1.62, 0.83, 0.64, 0.85, 0.69},
                                               {2.3, 0.95, 0.89, 0.88, 0.99},
                                               {15.5, 11.5, 12.5, 11.31, 11.93},
                                               {2.1, 1.7, 1.8, 1.2, 1.3},
                                               {17.5, 15.1, 14.9, 15.1, 14.8},
                                               {24.8, 13.5, 14.1, 12.5, 13.1}};

  Table t2;
  t2.name = "table2_methods";
  t2.title = "Table II: depth RMSE (cm) by method; ours (paper)";
  t2.columns = {"paths",
                "path",
                "Baseline",
                "Matrix Pencil",
                "IDFT",
                "MP+polish",
                "CRLB",
                "missed % (MP / IDFT)"};
  Table t3;
  t3.name = "table3_refinement";
  t3.title = "Table III: MP depth RMSE (cm) by refinement; ours (paper)";
  t3.columns = {"paths",
                "path",
                "Raw",
                "SC",
                "PDF",
                "SC+Cadzow",
                "PDF+Cadzow",
                "SC+polish",
                "IDFT SC",
                "CRLB"};
  Table ratio;
  ratio.name = "table3_crlb_ratio";
  ratio.title = "RMSE / CRLB (x CRLB) for the Table II and III columns";
  ratio.columns = {"paths",
                   "path",
                   "Raw",
                   "SC",
                   "PDF",
                   "SC+Cadzow",
                   "PDF+Cadzow",
                   "MP+polish",
                   "SC+polish",
                   "IDFT",
                   "IDFT SC"};

  int row = 0;
  double noise_variance = 0.0;
  for (const Case& c : cases) {
    std::vector<internal::EvalSpec> specs;
    for (const MethodSpec& m : methods) {
      const int max_paths = m.method == Method::kBaseline ? 1 : c.paths;
      const bool pdf =
          !m.refinements.empty() && m.refinements[0] == R::kPdfSelfCompensation;
      specs.push_back(
          {m, 16, max_paths, pdf ? bench.options().pdf_max_depth_m : 1e300});
    }
    auto eval = internal::Evaluate(
        bench, specs, c.pixels, options.frames, options.seed + row);
    if (!eval.ok()) return eval.status();
    noise_variance = eval->noise_variance;
    for (int k = 0; k < c.paths; ++k, ++row) {
      const auto cm = [&](int spec) {
        return 100 * eval->stats[spec][k].rmse();
      };
      const auto x = [&](int spec) {
        return Fmt(eval->stats[spec][k].ratio_to_crlb(), 1);
      };
      const std::string path_name = c.paths == 1 ? "-" : std::to_string(k + 1);
      const double crlb_cm = 100 * eval->stats[kMp][k].crlb();
      t2.AddRow({c.name,
                 path_name,
                 c.paths == 1 ? WithPaper(cm(kBase), p_base[row]) : "-",
                 WithPaper(cm(kMp), p_mp2[row]),
                 WithPaper(cm(kIdft), p_idft2[row]),
                 Fmt(cm(kPol)),
                 Fmt(crlb_cm, 3),
                 Fmt(100 * eval->stats[kMp][k].miss_fraction(), 1) + " / " +
                     Fmt(100 * eval->stats[kIdft][k].miss_fraction(), 1)});
      t3.AddRow({c.name,
                 path_name,
                 WithPaper(cm(kMp), p3[row][0]),
                 WithPaper(cm(kSc), p3[row][1]),
                 WithPaper(cm(kPdf), p3[row][2]),
                 WithPaper(cm(kScCad), p3[row][3]),
                 WithPaper(cm(kPdfCad), p3[row][4]),
                 Fmt(cm(kScPol)),
                 Fmt(cm(kIdftSc)),
                 Fmt(crlb_cm, 3)});
      ratio.AddRow({c.name,
                    path_name,
                    x(kMp),
                    x(kSc),
                    x(kPdf),
                    x(kScCad),
                    x(kPdfCad),
                    x(kPol),
                    x(kScPol),
                    x(kIdft),
                    x(kIdftSc)});
    }
  }

  ExperimentResult result;
  result.name = "multipath";
  result.heading = "Tables II and III: one, two and three paths";
  result.intro =
      "Simulated sensor with harmonic distortion and noise (as Table I). "
      "One path: " +
      std::to_string(options.one_path_positions) +
      " targets (a = 1) over the range. Two paths: a1 = 1 at 1 m, a2 = 1/4 "
      "swept over " +
      std::to_string(options.sweep_positions) +
      " depths in [3, 35) m. Three paths: 1 m (1), 4 m (1/4), the third "
      "(1/16) over " +
      std::to_string(options.sweep_positions) +
      " depths in [6, 15) m (sec. V-C). " + std::to_string(options.frames) +
      " noise realisations per geometry; each estimator fits exactly P "
      "paths; errors wrapped and paths matched to the truth by the best "
      "assignment. Raw = IRF-calibrated (fundamental of the calibration "
      "sweep); SC = eq. 19 from the sweep; PDF = eq. 21 with a stand-in PDF "
      "(sim_bench.h), scored only on geometries inside its support (all paths "
      "< " +
      Fmt(bench.options().pdf_max_depth_m, 2) +
      " m, the paper's "
      "'recoverable range'); Cadzow = Algorithm 1 (15 iterations, rank P); "
      "polish = "
      "tof::PolishPaths with real amplitudes. IDFT lambda = " +
      Fmt(lambda, 0) +
      ". Paper values in parentheses. A path the IDFT "
      "did not report (fewer peaks than P) is counted under 'missed' and "
      "left out of its RMSE. Noise variance per coefficient " +
      Fmt(noise_variance * 1e6, 1) + "e-6 (amplitude units).";
  result.tables = {std::move(t2), std::move(t3), std::move(ratio)};
  return result;
}

}  // namespace tof::accuracy
