#pragma once
// Per-path depth error of reconstructed depth maps against the simulator's
// ground truth.
//
// Definition (what `tof-client stream` prints):
//   At each macro-pixel the ground truth holds m paths g_1 < ... < g_m and
//   the estimate n paths e_1 < ... < e_n (non-NaN entries of the planes).
//   The shorter list is matched in full into the longer one by the
//   order-preserving assignment that minimises the summed squared depth
//   error (with m == n this is rank k <-> rank k). "Path k" is the k-th
//   nearest ground-truth path of a pixel. For path k:
//     pixels  = pixels whose truth has path k and an estimate matched to it,
//     rmse_m  = sqrt(mean over those pixels of (e_matched - g_k)^2),
//     missing = pixels whose truth has path k but no estimate was matched
//               (the estimator returned fewer paths); they are NOT in rmse_m.
//   Estimated paths matched to no truth path are counted as `spurious`
//   (over all pixels), also outside every rmse_m.
//   Depth errors are taken modulo the unambiguous range R: e - g is wrapped
//   into [-R/2, R/2), because a phasor cannot tell d from d + R.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "tof/status.h"

namespace tof::client {

// Per-path depth planes [paths][rows][cols], row-major float32, NaN = no
// path at that pixel (the DepthResult.depth_m layout). Non-owning.
struct DepthPlanesView {
  int rows = 0;
  int cols = 0;
  int paths = 0;
  std::span<const float> depth_m;
};

// Checks sizes: rows, cols >= 1, paths >= 0, depth_m.size() equals
// paths * rows * cols. `what` names the view in the error ("ground truth").
Status ValidateDepthPlanes(const DepthPlanesView& view, std::string_view what);

// d_est - d_true wrapped into [-R/2, R/2) when range_m > 0, plain otherwise.
double WrappedDepthError(double estimate_m, double truth_m, double range_m);

// The matching rule above for one pixel: `truth` and `estimate` sorted
// ascending. Returns, for each truth index, the matched estimate index or -1.
std::vector<int> MatchPaths(std::span<const double> truth,
                            std::span<const double> estimate,
                            double range_m);

struct PathRmse {
  int path = 0;             // 0-based rank; printed 1-based
  std::size_t pixels = 0;   // matched pixels in rmse_m
  std::size_t missing = 0;  // truth has the path, estimate did not
  double rmse_m = 0;        // NaN when pixels == 0
  double max_abs_error_m = 0;
};

struct RmseReport {
  std::size_t frames = 0;
  std::vector<PathRmse> paths;  // one per ground-truth path rank seen
  std::size_t spurious = 0;     // estimated paths matched to no truth
};

class PathRmseAccumulator final {
 public:
  // range_m: the plan's unambiguous range (37.47 m by default); 0 = no wrap.
  explicit PathRmseAccumulator(double range_m) : range_m_(range_m) {}

  // Adds one frame. Errors (and nothing is added): invalid views, or truth
  // and estimate of different rows/cols.
  Status Add(const DepthPlanesView& truth, const DepthPlanesView& estimate);
  RmseReport Report() const;

 private:
  struct Sums {
    double sum_sq = 0;
    double max_abs = 0;
    std::size_t pixels = 0;
    std::size_t missing = 0;
  };
  double range_m_;
  std::size_t frames_ = 0;
  std::size_t spurious_ = 0;
  std::vector<Sums> sums_;
};

// Machine-parseable lines, one per path then one for spurious paths:
//   rmse path=1 m=0.012345 pixels=1024 missing=0 max_abs_m=0.0456
//   rmse spurious=3 frames=10
// rmse_m is printed as "nan" when no pixel was matched.
std::string FormatRmseLines(const RmseReport& report);

}  // namespace tof::client
