// Fig. 10 / sec. V-B: when is the second of two paths still recovered?

#include <cmath>
#include <string>

#include "sim_common.h"
#include "tof/accuracy/sim_experiments.h"

namespace tof::accuracy {
namespace {

constexpr int kCopiesPerSeparation = 20;  // pixels per separation per frame

// Fraction of trials where both paths are within `limit` (a missed path
// counts as not recovered).
double Recovered(const std::vector<ErrorStats>& paths, double limit) {
  const ErrorStats& second = paths[1];
  const ErrorStats& first = paths[0];
  const int total = second.count() + second.misses();
  if (total == 0) return std::nan("");
  // FractionWithin is over found samples; rescale to all trials. The first
  // path is required too, through the smaller of the two fractions.
  const double f2 = second.FractionWithin(limit) * second.count() / total;
  const double f1 = first.FractionWithin(limit) * first.count() /
                    (first.count() + first.misses());
  return std::min(f1, f2);
}

}  // namespace

StatusOr<ExperimentResult> RunResolvability(
    const SimBench& bench, const ResolvabilityOptions& options) {
  if (options.ratio_positions < 1 || options.separations_m.empty() ||
      options.ratios.empty()) {
    return InvalidArgument("resolvability: empty sweep");
  }
  if (!(options.recovered_limit_m > 0) ||
      !(options.required_fraction > 0 && options.required_fraction <= 1)) {
    return InvalidArgument(
        "resolvability: recovered_limit_m must be > 0 and required_fraction "
        "in (0, 1]");
  }
  using R = Refinement;
  const std::vector<MethodSpec> methods = {
      {"MP", Method::kMatrixPencil, {R::kIrf}, false, 0},
      {"MP SC+polish", Method::kMatrixPencil, {R::kSelfCompensation}, true, 0},
      {"IDFT", Method::kIdft, {R::kIrf}, false, options.idft_lambda},
  };
  std::vector<internal::EvalSpec> specs;
  for (const auto& m : methods) specs.push_back({m, 16, 2});
  const double range = bench.plan().unambiguous_range_m();
  const double d1 = options.first_depth_m;
  const double limit = options.recovered_limit_m;

  Table sep;
  sep.name = "fig10_separation";
  sep.title = "Trials with both paths within " + Fmt(100 * limit, 0) +
              " cm (%), versus separation; a1 = 1 at " + Fmt(d1, 1) +
              " m, a2 = " + FmtRatio(options.separation_ratio);
  sep.columns = {"separation m"};
  for (const auto& m : methods) sep.columns.push_back(m.label + " %");
  sep.columns.push_back("MP 2nd RMSE cm");
  std::vector<double> smallest_sep(methods.size(), std::nan(""));
  std::vector<bool> sep_broken(methods.size(), false);
  // Sweep from the widest separation down; the smallest separation of an
  // unbroken run of successes is the resolution limit.
  std::vector<std::vector<std::string>> sep_rows;
  for (int i = static_cast<int>(options.separations_m.size()) - 1; i >= 0;
       --i) {
    const double s = options.separations_m[i];
    std::vector<std::vector<sim::ScenePath>> pixels(
        kCopiesPerSeparation,
        std::vector<sim::ScenePath>{{d1, 1.0},
                                    {d1 + s, options.separation_ratio}});
    auto eval = internal::Evaluate(
        bench, specs, pixels, options.frames, options.seed + i);
    if (!eval.ok()) return eval.status();
    std::vector<std::string> row{Fmt(s, 2)};
    for (std::size_t m = 0; m < methods.size(); ++m) {
      const double f = Recovered(eval->stats[m], limit);
      row.push_back(Fmt(100 * f, 0));
      if (!sep_broken[m] && f >= options.required_fraction) {
        smallest_sep[m] = s;
      } else {
        sep_broken[m] = true;
      }
    }
    row.push_back(Fmt(100 * eval->stats[0][1].rmse()));
    sep_rows.insert(sep_rows.begin(), row);
  }
  for (auto& r : sep_rows) sep.AddRow(std::move(r));

  Table ratio;
  ratio.name = "fig10_ratio";
  ratio.title = "Trials with both paths within " + Fmt(100 * limit, 0) +
                " cm (%), versus a2/a1; second path at " +
                std::to_string(options.ratio_positions) + " depths in [" +
                Fmt(d1 + 2.0, 1) + ", " + Fmt(range - 2.5, 1) + ") m";
  ratio.columns = {"a2/a1"};
  for (const auto& m : methods) ratio.columns.push_back(m.label + " %");
  ratio.columns.push_back("MP 2nd RMSE cm");
  std::vector<double> smallest_ratio(methods.size(), std::nan(""));
  std::vector<bool> ratio_broken(methods.size(), false);
  for (std::size_t i = 0; i < options.ratios.size(); ++i) {
    const double a2 = options.ratios[i];
    std::vector<std::vector<sim::ScenePath>> pixels;
    for (double d :
         internal::Spaced(d1 + 2.0, range - 2.5, options.ratio_positions)) {
      pixels.push_back({{d1, 1.0}, {d, a2}});
    }
    auto eval = internal::Evaluate(
        bench, specs, pixels, options.frames, options.seed + 100 + i);
    if (!eval.ok()) return eval.status();
    std::vector<std::string> row{FmtRatio(a2)};
    for (std::size_t m = 0; m < methods.size(); ++m) {
      const double f = Recovered(eval->stats[m], limit);
      row.push_back(Fmt(100 * f, 0));
      if (!ratio_broken[m] && f >= options.required_fraction) {
        smallest_ratio[m] = a2;
      } else {
        ratio_broken[m] = true;
      }
    }
    row.push_back(Fmt(100 * eval->stats[0][1].rmse()));
    ratio.AddRow(std::move(row));
  }

  Table summary;
  summary.name = "fig10_summary";
  summary.title = "Resolvability limits (recovered: >= " +
                  Fmt(100 * options.required_fraction, 0) +
                  " % of trials with both paths within " + Fmt(100 * limit, 0) +
                  " cm)";
  summary.columns = {
      "method", "smallest separation m", "smallest a2/a1", "paper"};
  for (std::size_t m = 0; m < methods.size(); ++m) {
    std::string paper = "-";
    if (methods[m].label == "MP") {
      paper = "1 m (2nd at 2 m, a2 = 1/8); a2 down to 5 %";
    } else if (methods[m].label == "IDFT") {
      paper = "2nd only from 3.5 to 17 m, with gaps";
    }
    summary.AddRow({methods[m].label,
                    Fmt(smallest_sep[m], 2),
                    std::isnan(smallest_ratio[m])
                        ? "-"
                        : Fmt(100 * smallest_ratio[m], 0) + " %",
                    paper});
  }

  ExperimentResult result;
  result.name = "resolvability";
  result.heading = "Fig. 10: two-path resolvability";
  result.intro =
      "Simulated sensor with harmonic distortion and noise, 16 frequencies, "
      "two paths fitted. Separation sweep: " +
      std::to_string(kCopiesPerSeparation) + " pixels x " +
      std::to_string(options.frames) +
      " frames per separation. Ratio sweep: one pixel per depth x " +
      std::to_string(options.frames) +
      " frames. A configuration counts as resolved when at least " +
      Fmt(100 * options.required_fraction, 0) +
      " % of its trials have both paths within " + Fmt(100 * limit, 0) +
      " cm; the limit is the last value of an unbroken run of resolved "
      "configurations, from easy to hard. IDFT lambda = " +
      Fmt(options.idft_lambda, 0) + ", minimum peak separation 1 m.";
  result.tables = {std::move(summary), std::move(sep), std::move(ratio)};
  return result;
}

}  // namespace tof::accuracy
