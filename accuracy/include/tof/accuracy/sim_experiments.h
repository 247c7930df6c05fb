#pragma once
// Experiments on the simulated sensor (sim_bench.h: harmonic distortion,
// shot/read/ADC noise, calibration from a sweep). Each pixel of a rendered
// frame is one trial; `frames` noise realisations per geometry.
//
//   frequencies    Table I: single targets at 200 equally spaced depths over
//                  [0, 37.5) m; RMSE of MP and IDFT for N = 1, 2, 4, 8, 16.
//   multipath      Tables II and III: one, two and three paths; baseline,
//                  MP, IDFT (Table II) and MP with SC / PDF-SC / Cadzow
//                  (Table III), plus the polishing stage.
//   resolvability  Fig. 10 / sec. V-B: smallest separation and smallest
//                  amplitude ratio at which the second path is recovered.
//   timing         Fig. 12: MAE versus compute time (IDFT over lambda, MP).
//   percentile     Table V metric on the corner scene or a transient cube.

#include <cstdint>
#include <string>
#include <vector>

#include "tof/accuracy/experiment.h"
#include "tof/accuracy/sim_bench.h"
#include "tof/status.h"

namespace tof::accuracy {

struct FrequenciesOptions {
  int positions = 200;
  int frames = 5;
  std::vector<int> frequency_counts = {1, 2, 4, 8, 16};
  double idft_lambda = 1000.0;
  std::uint64_t seed = 11;
};
StatusOr<ExperimentResult> RunFrequencies(const SimBench& bench,
                                          const FrequenciesOptions& options);

struct MultipathOptions {
  int one_path_positions = 200;  // single target over the whole range
  int sweep_positions = 100;     // positions of the swept last path
  int frames = 3;
  std::uint64_t seed = 12;
  double idft_lambda = 1000.0;
};
StatusOr<ExperimentResult> RunMultipath(const SimBench& bench,
                                        const MultipathOptions& options);

struct ResolvabilityOptions {
  int frames = 5;
  std::uint64_t seed = 13;
  double first_depth_m = 1.0;
  // Separation sweep (second path at first + s), a2 = a1 * separation_ratio.
  std::vector<double> separations_m = {
      0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 6.0};
  double separation_ratio = 0.125;  // 1/8 as in sec. V-B
  // Ratio sweep: second path at every one of `ratio_positions` depths over
  // [first + 2 m, range - 2.5 m).
  std::vector<double> ratios = {
      0.5, 0.25, 0.125, 0.0625, 0.05, 0.04, 0.03, 0.02, 0.01};
  int ratio_positions = 60;
  double recovered_limit_m = 0.15;  // |error| <= this counts as recovered
  double required_fraction = 0.95;  // of the trials of one configuration
  double idft_lambda = 1000.0;
};
StatusOr<ExperimentResult> RunResolvability(
    const SimBench& bench, const ResolvabilityOptions& options);

struct TimingOptions {
  int positions = 200;
  int frames = 2;
  std::uint64_t seed = 14;
  std::vector<double> lambdas = {1, 2, 5, 10, 20, 50, 100, 200, 500, 1000};
};
StatusOr<ExperimentResult> RunTiming(const SimBench& bench,
                                     const TimingOptions& options);

struct PercentileOptions {
  // Empty: the built-in corner scene; else a (rows, cols, bins) .npy cube.
  std::string transient_npy;
  double bin_width_s = 33.33e-12;  // iToF2dToF renders
  double transient_scale = 1.0;
  int macro_rows = 48;
  int macro_cols = 64;
  int max_paths = 2;         // paths fitted; depth = strongest
  double max_depth_m = 7.5;  // truth beyond is masked, as in [44]
  std::uint64_t seed = 15;
  double idft_lambda = 100.0;  // as the paper's Table V
};
StatusOr<ExperimentResult> RunPercentile(const SimBench& bench,
                                         const PercentileOptions& options);

}  // namespace tof::accuracy
