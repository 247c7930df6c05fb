// Fig. 13: RMSE versus SNR for several numbers of frequencies.

#include <cmath>
#include <string>

#include "tof/accuracy/ideal_experiments.h"
#include "tof/accuracy/ideal_model.h"
#include "tof/crlb.h"
#include "tof/matrix_pencil.h"
#include "tof/path_polish.h"

namespace tof::accuracy {

StatusOr<std::vector<SnrPoint>> RunSnrSweepTrials(
    const SnrSweepOptions& options) {
  if (options.trials < 1) return InvalidArgument("trials must be >= 1");
  if (!(options.second_amplitude > 0 && options.second_amplitude <= 1)) {
    return InvalidArgument("second_amplitude must be in (0, 1]");
  }
  TOF_RETURN_IF_ERROR(ValidateGeometry(options.geometry));
  std::vector<SnrPoint> points;
  for (int n : options.frequency_counts) {
    auto plan = FrequencyPlan::FirstHarmonics(n);
    if (!plan.ok()) return plan.status();
    auto pencil = MakeMatrixPencilEstimator(*plan);
    if (!pencil.ok()) return pencil.status();
    const double range = plan->unambiguous_range_m();
    for (int p : {1, 2}) {
      const std::vector<double> amps_all{1.0, options.second_amplitude};
      const std::span<const double> amps(amps_all.data(), p);
      for (double snr : options.snrs_db) {
        SnrPoint point;
        point.frequencies = n;
        point.paths = p;
        point.snr_db = snr;
        point.supported =
            p <= (*pencil)->max_supported_paths() && 2 * p <= 2 * n;
        if (!point.supported) {
          points.push_back(point);
          continue;
        }
        Rng rng(options.seed + 100000 * n + 1000 * p +
                static_cast<std::uint64_t>(snr * 10 + 500));
        auto sigma2 = NoiseVarianceForSnr(snr, amps);
        if (!sigma2.ok()) return sigma2.status();
        for (int t = 0; t < options.trials; ++t) {
          std::vector<double> depths;
          if (p == 1) {
            depths = {rng.Uniform(0.0, range)};
          } else {
            depths = DrawDepths(options.geometry, p, &rng);
          }
          StatusOr<IdealTrial> trial =
              RunIdealTrial(*plan, **pencil, depths, amps, *sigma2, &rng);
          if (!trial.ok()) return trial.status();
          PixelPaths polished = trial->estimate;
          TOF_RETURN_IF_ERROR(PolishPaths(*plan, trial->x, {}, &polished));
          point.pencil.Add(MatchPaths(trial->estimate, depths, range, amps)[0]);
          point.polished.Add(MatchPaths(polished, depths, range, amps)[0]);
          point.pencil.AddBound(trial->crlb_m[0]);
          point.polished.AddBound(trial->crlb_m[0]);
        }
        points.push_back(point);
      }
    }
  }
  return points;
}

StatusOr<ExperimentResult> RunSnrSweep(const SnrSweepOptions& options) {
  auto points = RunSnrSweepTrials(options);
  if (!points.ok()) return points.status();
  ExperimentResult result;
  result.name = "snr";
  result.heading = "Fig. 13: depth RMSE versus SNR";
  result.intro =
      "Ideal model (clean sinusoids, as the paper's Fig. 13), complex white "
      "Gaussian noise, SNR = a1^2 / sigma^2 per coefficient (crlb.h). One "
      "path: depth uniform over the range; two paths: a2 = " +
      FmtRatio(options.second_amplitude) + " a1, first depth uniform in [" +
      Fmt(options.geometry.first_min_m, 1) + ", " +
      Fmt(options.geometry.first_max_m, 1) + ") m, separation " +
      Fmt(options.geometry.min_separation_m, 1) + "-" +
      Fmt(options.geometry.max_separation_m, 1) +
      " m; first path's RMSE shown, as in the paper. Harmonics l = 1..N of "
      "4 MHz. " +
      std::to_string(options.trials) + " trials per point, seed " +
      std::to_string(options.seed) +
      ". '-': the pencil cannot fit two paths from N = 2 coefficients "
      "(P <= floor(2N/3)). Plot: `accuracy-snr.png`.";
  Table table;
  table.name = "fig13_snr";
  table.title = "First-path depth RMSE (cm) versus SNR";
  table.columns = {"N",
                   "paths",
                   "SNR dB",
                   "pencil cm",
                   "pencil std-err cm",
                   "polish cm",
                   "CRLB cm",
                   "pencil x CRLB",
                   "polish x CRLB"};
  for (const SnrPoint& pt : *points) {
    if (!pt.supported) {
      table.AddRow({std::to_string(pt.frequencies),
                    std::to_string(pt.paths),
                    Fmt(pt.snr_db, 0),
                    "-",
                    "-",
                    "-",
                    "-",
                    "-",
                    "-"});
      continue;
    }
    // Standard error of the RMSE estimate (delta method on the MSE).
    const double se = pt.pencil.rmse() / std::sqrt(2.0 * pt.pencil.count());
    table.AddRow({std::to_string(pt.frequencies),
                  std::to_string(pt.paths),
                  Fmt(pt.snr_db, 0),
                  Fmt(100 * pt.pencil.rmse(), 3),
                  Fmt(100 * se, 3),
                  Fmt(100 * pt.polished.rmse(), 3),
                  Fmt(100 * pt.pencil.crlb(), 3),
                  Fmt(pt.pencil.ratio_to_crlb(), 2),
                  Fmt(pt.polished.ratio_to_crlb(), 2)});
  }
  result.tables.push_back(std::move(table));
  result.findings =
      "RMSE falls with SNR (about 10x per 20 dB above the threshold) and "
      "with N at every SNR, as in Fig. 13. Below the threshold SNR the "
      "errors are outliers (wrong path or wrap), and no estimator follows the "
      "bound there.";
  return result;
}

}  // namespace tof::accuracy
