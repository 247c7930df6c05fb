#pragma once
// Shared machinery of the simulator experiments (internal).

#include <cstdint>
#include <vector>

#include "tof/accuracy/error_stats.h"
#include "tof/accuracy/method_chain.h"
#include "tof/accuracy/sim_bench.h"
#include "tof/sim/scene.h"
#include "tof/status.h"

namespace tof::accuracy::internal {

// A configuration to evaluate on the first `frequencies` coefficients.
struct EvalSpec {
  MethodSpec method;
  int frequencies = 16;
  int max_paths = 1;
  // Pixels with a true path at or beyond this depth are not scored for this
  // spec (the PDF compensation's support ends at 18.75 m).
  double max_truth_depth_m = 1e300;
};

struct EvalResult {
  // stats[spec][path] over all pixels and frames (paths in depth order).
  std::vector<std::vector<ErrorStats>> stats;
  std::vector<double> estimate_s;   // per spec: estimator + polish time
  std::vector<double> refine_s;     // per spec
  double noise_variance = 0.0;      // per coefficient, amplitude units
  long long pixel_evaluations = 0;  // per spec
};

// Renders `frames` frames of `pixels` (each a depth-sorted path list) and
// runs every spec on each. The CRLB of each pixel's paths (real amplitudes,
// the bench's measured noise variance, the spec's frequencies) is added to
// the stats. Frame indices are seed * 1000 + f.
StatusOr<EvalResult> Evaluate(
    const SimBench& bench,
    const std::vector<EvalSpec>& specs,
    const std::vector<std::vector<sim::ScenePath>>& pixels,
    int frames,
    std::uint64_t seed);

// n depths equally spaced over [lo, hi) (hi excluded).
std::vector<double> Spaced(double lo, double hi, int n);

}  // namespace tof::accuracy::internal
