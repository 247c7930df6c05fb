// RMSE against the Cramer-Rao bound on the ideal model.

#include <cmath>
#include <string>

#include "tof/accuracy/ideal_experiments.h"
#include "tof/accuracy/ideal_model.h"
#include "tof/crlb.h"
#include "tof/matrix_pencil.h"
#include "tof/path_polish.h"

namespace tof::accuracy {

Status ValidateGeometry(const Geometry& g) {
  if (!(g.first_min_m >= 0 && g.first_max_m > g.first_min_m &&
        g.min_separation_m > 0 && g.max_separation_m >= g.min_separation_m)) {
    return InvalidArgument(
        "geometry: need 0 <= first_min_m < first_max_m and "
        "0 < min_separation_m <= max_separation_m");
  }
  return Status::Ok();
}

std::vector<double> DrawDepths(const Geometry& g, int paths, Rng* rng) {
  std::vector<double> d(paths);
  d[0] = rng->Uniform(g.first_min_m, g.first_max_m);
  for (int k = 1; k < paths; ++k) {
    d[k] = d[k - 1] + rng->Uniform(g.min_separation_m, g.max_separation_m);
  }
  return d;
}

StatusOr<IdealTrial> RunIdealTrial(const FrequencyPlan& plan,
                                   const Estimator& estimator,
                                   std::span<const double> depths_m,
                                   std::span<const double> amplitudes,
                                   double noise_variance,
                                   Rng* rng) {
  IdealTrial trial;
  trial.x = IdealCoefficients(plan, depths_m, amplitudes);
  AddWhiteNoise(noise_variance, rng, &trial.x);
  auto bound = DepthCramerRaoBound(plan, depths_m, amplitudes, noise_variance);
  if (!bound.ok()) return bound.status();
  trial.crlb_m = std::move(bound).value();
  TOF_RETURN_IF_ERROR(estimator.Estimate(
      trial.x, static_cast<int>(depths_m.size()), &trial.estimate));
  return trial;
}

StatusOr<std::vector<EfficiencyRow>> RunEfficiencyTrials(
    const EfficiencyOptions& options) {
  if (options.trials < 1) return InvalidArgument("trials must be >= 1");
  TOF_RETURN_IF_ERROR(ValidateGeometry(options.geometry));
  auto plan = FrequencyPlan::FirstHarmonics(options.frequencies);
  if (!plan.ok()) return plan.status();
  auto pencil = MakeMatrixPencilEstimator(*plan);
  if (!pencil.ok()) return pencil.status();
  const double range = plan->unambiguous_range_m();
  PolishOptions real_polish;
  PolishOptions complex_polish;
  complex_polish.amplitude_model = AmplitudeModel::kComplex;

  std::vector<EfficiencyRow> rows;
  for (int p : options.path_counts) {
    if (p < 1 || p > static_cast<int>(options.amplitudes.size())) {
      return InvalidArgument("path count " + std::to_string(p) +
                             " needs that many amplitudes");
    }
    for (double snr : options.snrs_db) {
      // One stream per case, so adding a case does not change the others.
      Rng rng(options.seed + 1000 * p + static_cast<std::uint64_t>(snr * 10));
      const std::span<const double> amps(options.amplitudes.data(), p);
      auto sigma2 = NoiseVarianceForSnr(snr, amps);
      if (!sigma2.ok()) return sigma2.status();
      std::vector<EfficiencyRow> case_rows(p);
      for (int k = 0; k < p; ++k) {
        case_rows[k].paths = p;
        case_rows[k].snr_db = snr;
        case_rows[k].path = k;
      }
      for (int t = 0; t < options.trials; ++t) {
        const std::vector<double> depths =
            DrawDepths(options.geometry, p, &rng);
        StatusOr<IdealTrial> trial =
            RunIdealTrial(*plan, **pencil, depths, amps, *sigma2, &rng);
        if (!trial.ok()) return trial.status();
        const PhasorVector& x = trial->x;
        const std::vector<double>& bound = trial->crlb_m;
        const PixelPaths& est = trial->estimate;
        PixelPaths polished = est;
        TOF_RETURN_IF_ERROR(PolishPaths(*plan, x, real_polish, &polished));
        PixelPaths polished_c = est;
        TOF_RETURN_IF_ERROR(PolishPaths(*plan, x, complex_polish, &polished_c));
        const auto e0 = MatchPaths(est, depths, range, amps);
        const auto e1 = MatchPaths(polished, depths, range, amps);
        const auto e2 = MatchPaths(polished_c, depths, range, amps);
        for (int k = 0; k < p; ++k) {
          case_rows[k].pencil.Add(e0[k]);
          case_rows[k].polished.Add(e1[k]);
          case_rows[k].polished_complex.Add(e2[k]);
          case_rows[k].pencil.AddBound(bound[k]);
          case_rows[k].polished.AddBound(bound[k]);
          case_rows[k].polished_complex.AddBound(bound[k]);
        }
      }
      rows.insert(rows.end(), case_rows.begin(), case_rows.end());
    }
  }
  return rows;
}

StatusOr<ExperimentResult> RunEfficiency(const EfficiencyOptions& options) {
  auto rows = RunEfficiencyTrials(options);
  if (!rows.ok()) return rows.status();
  ExperimentResult result;
  result.name = "efficiency";
  result.heading = "Cramer-Rao bound: matrix pencil vs. polished pencil";
  const Geometry& g = options.geometry;
  result.intro =
      "Ideal model X_l = sum_k a_k exp(-j l w0 t_k) + n_l, N = " +
      std::to_string(options.frequencies) +
      ", f0 = 4 MHz, real amplitudes (1, 1/4, 1/16), complex white Gaussian "
      "noise; SNR = a_max^2 / sigma^2 per coefficient (crlb.h). First depth "
      "uniform in [" +
      Fmt(g.first_min_m, 1) + ", " + Fmt(g.first_max_m, 1) +
      ") m, each further path " + Fmt(g.min_separation_m, 1) + "-" +
      Fmt(g.max_separation_m, 1) + " m beyond the previous; " +
      std::to_string(options.trials) + " trials per case, seed " +
      std::to_string(options.seed) +
      ". CRLB = sqrt(mean over trials of the bound's variance) for real "
      "amplitudes; 'x CRLB' = RMSE / CRLB. 'polish' is variable "
      "projection / damped Newton with real amplitudes started from the pencil "
      "(tof::PolishPaths); 'polish (complex a)' frees a phase per path.";
  Table table;
  table.name = "efficiency";
  table.title = "Depth RMSE (mm) and ratio to the CRLB";
  table.columns = {"paths",
                   "SNR dB",
                   "path",
                   "CRLB mm",
                   "pencil mm",
                   "pencil x CRLB",
                   "polish mm",
                   "polish x CRLB",
                   "polish (complex a) x CRLB"};
  double worst_polish = 0.0;
  double min_pencil = 1e9;
  double max_pencil = 0.0;
  for (const EfficiencyRow& r : *rows) {
    table.AddRow({std::to_string(r.paths),
                  Fmt(r.snr_db, 0),
                  std::to_string(r.path + 1),
                  Fmt(1e3 * r.pencil.crlb(), 3),
                  Fmt(1e3 * r.pencil.rmse(), 3),
                  Fmt(r.pencil.ratio_to_crlb(), 2),
                  Fmt(1e3 * r.polished.rmse(), 3),
                  Fmt(r.polished.ratio_to_crlb(), 2),
                  Fmt(r.polished_complex.ratio_to_crlb(), 2)});
    worst_polish = std::max(worst_polish, r.polished.ratio_to_crlb());
    min_pencil = std::min(min_pencil, r.pencil.ratio_to_crlb());
    max_pencil = std::max(max_pencil, r.pencil.ratio_to_crlb());
  }
  result.tables.push_back(std::move(table));
  result.findings =
      "The plain forward-backward pencil sits at " + Fmt(min_pencil, 2) + "-" +
      Fmt(max_pencil, 2) +
      "x the bound; polishing with real amplitudes brings every path to at "
      "most " +
      Fmt(worst_polish, 2) +
      "x (asserted <= 1.1x in tests/accuracy/crlb_efficiency_test.cc). "
      "Polishing with complex amplitudes stays near the pencil: the gain "
      "comes from using the real-amplitude model (the absolute phase of every "
      "coefficient carries depth information once the IRF is calibrated).";
  return result;
}

}  // namespace tof::accuracy
