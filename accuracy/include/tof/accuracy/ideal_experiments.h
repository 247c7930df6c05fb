#pragma once
// Experiments on the ideal model (ideal_model.h): no harmonic distortion,
// complex white Gaussian noise at a set SNR (crlb.h's definition). These
// measure precision against the Cramer-Rao bound.
//
//   efficiency  RMSE / CRLB of the matrix pencil, the pencil polished with
//               real amplitudes, and polished with complex amplitudes, for
//               P = 1, 2, 3 paths (amplitudes 1, 1/4, 1/16), SNR 30/40 dB.
//   snr         Fig. 13: first-path RMSE vs SNR for N = 2, 4, 8, 16, one and
//               two paths (a2 = a1 / 4), pencil and pencil + polish, CRLB.

#include <cstdint>
#include <span>
#include <vector>

#include "tof/accuracy/error_stats.h"
#include "tof/accuracy/experiment.h"
#include "tof/estimator.h"
#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/pixel_paths.h"
#include "tof/status.h"

namespace tof::accuracy {

// Random geometry shared by the ideal-model experiments: the first depth
// uniform in [first_min_m, first_max_m), each further path a uniform
// separation in [min_separation_m, max_separation_m) beyond the previous.
struct Geometry {
  double first_min_m = 0.5;
  double first_max_m = 10.0;
  double min_separation_m = 2.0;
  double max_separation_m = 8.0;
};

Status ValidateGeometry(const Geometry& geometry);
class Rng;
// P depths drawn from `geometry` (sorted, may exceed the range for long
// separations; callers keep first_max + (P-1) max_separation < range).
std::vector<double> DrawDepths(const Geometry& geometry, int paths, Rng* rng);

// One Monte Carlo trial on the ideal model: the noisy coefficients of the
// paths (white noise of variance noise_variance), the Cramer-Rao bound of
// each path's depth, and the estimator's answer with depths.size() paths.
struct IdealTrial {
  PhasorVector x;
  std::vector<double> crlb_m;
  PixelPaths estimate;
};
StatusOr<IdealTrial> RunIdealTrial(const FrequencyPlan& plan,
                                   const Estimator& estimator,
                                   std::span<const double> depths_m,
                                   std::span<const double> amplitudes,
                                   double noise_variance,
                                   Rng* rng);

struct EfficiencyOptions {
  int trials = 1000;  // per (P, SNR) case
  std::uint64_t seed = 20261213;
  std::vector<int> path_counts = {1, 2, 3};
  std::vector<double> snrs_db = {30.0, 40.0};
  std::vector<double> amplitudes = {1.0, 0.25, 1.0 / 16};  // >= max P
  int frequencies = 16;                                    // l = 1..N at 4 MHz
  Geometry geometry;
};

// One row per (P, SNR, path): the statistics of each method.
struct EfficiencyRow {
  int paths = 0;
  double snr_db = 0.0;
  int path = 0;  // 0-based
  ErrorStats pencil;
  ErrorStats polished;          // real amplitudes (the physical model)
  ErrorStats polished_complex;  // complex amplitudes
};

// Errors: invalid options (trials < 1, P outside 1..amplitudes.size(),
// bad geometry) or any estimator error.
StatusOr<std::vector<EfficiencyRow>> RunEfficiencyTrials(
    const EfficiencyOptions& options);
StatusOr<ExperimentResult> RunEfficiency(const EfficiencyOptions& options);

struct SnrSweepOptions {
  int trials = 300;  // per (N, SNR, P)
  std::uint64_t seed = 20261214;
  std::vector<int> frequency_counts = {2, 4, 8, 16};
  std::vector<double> snrs_db = {
      0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60};
  double second_amplitude = 0.25;  // a2 / a1 of the two-path case
  Geometry geometry;
};

struct SnrPoint {
  int frequencies = 0;
  int paths = 0;
  double snr_db = 0.0;
  bool supported = true;  // false: the pencil cannot fit P paths from N
  ErrorStats pencil;      // first path
  ErrorStats polished;    // first path
};

StatusOr<std::vector<SnrPoint>> RunSnrSweepTrials(
    const SnrSweepOptions& options);
StatusOr<ExperimentResult> RunSnrSweep(const SnrSweepOptions& options);

}  // namespace tof::accuracy
