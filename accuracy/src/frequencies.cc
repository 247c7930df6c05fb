// Table I: RMSE versus the number of frequencies, single targets.

#include <cmath>
#include <string>

#include "sim_common.h"
#include "tof/accuracy/sim_experiments.h"
#include "tof/units.h"

namespace tof::accuracy {

StatusOr<ExperimentResult> RunFrequencies(const SimBench& bench,
                                          const FrequenciesOptions& options) {
  if (options.positions < 1) return InvalidArgument("positions must be >= 1");
  // The paper's Table I (cm), for 1, 2, 4, 8, 16 frequencies.
  const std::vector<int> paper_n = {1, 2, 4, 8, 16};
  const std::vector<double> paper_mp = {27.74, 13.79, 3.31, 2.65, 1.58};
  const std::vector<double> paper_idft = {26.72, 11.35, 3.81, 2.62, 1.41};

  const double range = bench.plan().unambiguous_range_m();
  std::vector<std::vector<sim::ScenePath>> pixels;
  for (double d : internal::Spaced(0.0, range, options.positions)) {
    pixels.push_back({{d, 1.0}});
  }
  std::vector<internal::EvalSpec> specs;
  for (int n : options.frequency_counts) {
    MethodSpec mp{"MP", Method::kMatrixPencil, {Refinement::kIrf}, false, 0};
    MethodSpec idft{
        "IDFT", Method::kIdft, {Refinement::kIrf}, false, options.idft_lambda};
    MethodSpec polish{
        "MP+polish", Method::kMatrixPencil, {Refinement::kIrf}, true, 0};
    specs.push_back({mp, n, 1});
    specs.push_back({idft, n, 1});
    specs.push_back({polish, n, 1});
  }
  auto eval =
      internal::Evaluate(bench, specs, pixels, options.frames, options.seed);
  if (!eval.ok()) return eval.status();

  ExperimentResult result;
  result.name = "frequencies";
  result.heading = "Table I: RMSE versus number of frequencies";
  result.intro =
      "Simulated sensor (tof_sim: default harmonic distortion, 5 ns pulse, "
      "shot/read/ADC noise, 20 000 e- per subframe for a = 1), IRF "
      "calibrated from a sweep; " +
      std::to_string(options.positions) +
      " single targets (a = 1) equally spaced over [0, " + Fmt(range, 2) +
      ") m, " + std::to_string(options.frames) +
      " noise realisations each, the first N harmonics l = 1..N. IDFT with "
      "lambda = " +
      Fmt(options.idft_lambda, 0) +
      ". Errors wrapped modulo the range. CRLB: real amplitudes at the "
      "measured noise variance (" +
      Fmt(eval->noise_variance * 1e6, 1) + "e-6 per coefficient, i.e. " +
      Fmt(10 * std::log10(1.0 / eval->noise_variance), 1) +
      " dB SNR). Plot: `accuracy-frequencies.png`.";
  Table table;
  table.name = "table1_frequencies";
  table.title = "Depth RMSE (cm), single target";
  table.columns = {"N",
                   "MP cm",
                   "paper MP cm",
                   "IDFT cm",
                   "paper IDFT cm",
                   "MP+polish cm",
                   "CRLB cm",
                   "MP x CRLB",
                   "IDFT x CRLB",
                   "MP+polish x CRLB"};
  for (std::size_t i = 0; i < options.frequency_counts.size(); ++i) {
    const int n = options.frequency_counts[i];
    const ErrorStats& mp = eval->stats[3 * i][0];
    const ErrorStats& idft = eval->stats[3 * i + 1][0];
    const ErrorStats& pol = eval->stats[3 * i + 2][0];
    double pm = std::nan(""), pi = std::nan("");
    for (std::size_t j = 0; j < paper_n.size(); ++j) {
      if (paper_n[j] == n) {
        pm = paper_mp[j];
        pi = paper_idft[j];
      }
    }
    table.AddRow({std::to_string(n),
                  Fmt(100 * mp.rmse()),
                  Fmt(pm),
                  Fmt(100 * idft.rmse()),
                  Fmt(pi),
                  Fmt(100 * pol.rmse()),
                  Fmt(100 * mp.crlb(), 3),
                  Fmt(mp.ratio_to_crlb(), 1),
                  Fmt(idft.ratio_to_crlb(), 1),
                  Fmt(pol.ratio_to_crlb(), 1)});
  }
  result.tables.push_back(std::move(table));
  return result;
}

}  // namespace tof::accuracy
