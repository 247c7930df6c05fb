#include "tof/idft_estimator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "estimator_support.h"
#include "tof/units.h"

namespace tof {
namespace {

class IdftEstimator final : public Estimator {
 public:
  IdftEstimator(FrequencyPlan plan, IdftOptions options)
      : plan_(std::move(plan)), options_(options) {
    const int n = plan_.size();
    grid_size_ =
        std::max(1, static_cast<int>(std::lround(options_.lambda * n)));
    period_s_ = DepthToDelay(plan_.unambiguous_range_m());
    step_s_ = period_s_ / grid_size_;
    // Back-projection kernel of eq. 13: kernel(n, l) = exp(+j w_l t_n) / N.
    kernel_.resize(grid_size_, n);
    for (int g = 0; g < grid_size_; ++g) {
      const double t = g * step_s_;
      for (int l = 0; l < n; ++l) {
        kernel_(g, l) = std::polar(1.0 / n, plan_.angular_frequency(l) * t);
      }
    }
    const double separation_s = DepthToDelay(options_.min_separation_m);
    min_separation_bins_ = static_cast<int>(std::ceil(separation_s / step_s_));
    // |x(t)| is a trigonometric polynomial whose fastest term makes
    // max_cycles oscillations per period, so its bumps are >= period /
    // max_cycles wide. A coarse grid of kCoarsePointsPerCycle points per
    // such oscillation sees every bump as a coarse local maximum; only the
    // fine grid around those is evaluated (see FindPeaks).
    double max_cycles = 1.0;
    for (int l = 0; l < n; ++l) {
      max_cycles =
          std::max(max_cycles, plan_.angular_frequency(l) * period_s_ / kTwoPi);
    }
    coarse_step_ = static_cast<int>(
        std::floor(grid_size_ / (kCoarsePointsPerCycle * max_cycles)));
    if (coarse_step_ >= kMinCoarseStep) {
      const int coarse = (grid_size_ + coarse_step_ - 1) / coarse_step_;
      coarse_kernel_.resize(coarse, n);
      for (int k = 0; k < coarse; ++k) {
        coarse_kernel_.row(k) = kernel_.row(k * coarse_step_);
      }
    }
  }

  std::string_view name() const override { return "idft"; }
  int max_supported_paths() const override {
    return std::min(kMaxPaths, plan_.size());
  }

  Status Estimate(const Eigen::Ref<const PhasorVector>& x,
                  int max_paths,
                  PixelPaths* out) const override {
    TOF_RETURN_IF_ERROR(internal::CheckEstimateInput(
        name(), x, plan_.size(), max_paths, max_supported_paths()));
    *out = PixelPaths{};
    std::vector<Peak> peaks;
    double strongest = 0;  // largest |x_n|^2
    FindPeaks(x, &peaks, &strongest);
    if (!(strongest > 0)) {
      out->residual = 0.0;
      return Status::Ok();
    }
    // Peaks above the threshold (on |x_n|, so squared on |x_n|^2),
    // strongest first.
    const double floor = options_.relative_peak_threshold *
                         options_.relative_peak_threshold * strongest;
    peaks.erase(
        std::remove_if(peaks.begin(),
                       peaks.end(),
                       [&](const Peak& p) { return !(p.power >= floor); }),
        peaks.end());
    std::stable_sort(
        peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) {
          return a.power > b.power;
        });
    const int g = grid_size_;
    std::vector<Peak> chosen;
    for (const Peak& p : peaks) {
      if (static_cast<int>(chosen.size()) == max_paths) break;
      bool far_enough = true;
      for (const Peak& q : chosen) {
        const int d = std::abs(p.index - q.index);
        if (std::min(d, g - d) < min_separation_bins_) {
          far_enough = false;
          break;
        }
      }
      if (far_enough) chosen.push_back(p);
    }
    out->count = static_cast<int>(chosen.size());
    for (int k = 0; k < out->count; ++k) {
      out->depth_m[k] = DelayToDepth(chosen[k].index * step_s_);
      out->amplitude[k] = std::sqrt(chosen[k].power);
    }
    SortPathsByDepth(out);
    internal::FitAmplitudes(plan_, x, /*set_amplitudes=*/false, out);
    return Status::Ok();
  }

 private:
  static constexpr double kCoarsePointsPerCycle = 16.0;
  static constexpr int kWindowCoarseCells = 2;  // fine grid +- this around
  // Below this many fine points per coarse point the whole grid is cheaper.
  static constexpr int kMinCoarseStep = 4;

  struct Peak {
    int index;     // grid point n
    double power;  // |x_n|^2
  };

  // |x_n|^2. The search compares squares: the same order as |x_n| without
  // a hypot per grid point (which took half the estimator's time).
  double PowerAt(const Eigen::Ref<const PhasorVector>& x, int n) const {
    return std::norm((kernel_.row(n) * x).value());
  }

  // Local maxima of |x_n| on the circular grid (|x_n| >= left neighbour,
  // > right neighbour), in grid order, with their |x_n|^2, and the largest
  // |x_n|^2 in *strongest. Small grids: every point. Otherwise a coarse pass
  // of kCoarsePointsPerCycle points per oscillation of the fastest term:
  // a bump of |x(t)| spans at least that many coarse points, so every bump
  // shows as a coarse local maximum, and the fine grid within one coarse
  // cell of it rises to a single top and falls. Its local maximum there is
  // the first point that is higher than its right neighbour: a binary
  // search (2 log2(2 coarse_step) points instead of the whole cell pair).
  // Where the point found is not a local maximum (the bump is not single-
  // topped at this resolution), the fine grid within kWindowCoarseCells
  // cells is evaluated point by point. The result is the full grid's
  // (tests/core/estimator_test.cc compares, lambda 100 and 1000).
  void FindPeaks(const Eigen::Ref<const PhasorVector>& x,
                 std::vector<Peak>* peaks,
                 double* strongest) const {
    const int g = grid_size_;
    if (options_.full_grid || coarse_step_ < kMinCoarseStep) {
      const Eigen::VectorXd power = (kernel_ * x).cwiseAbs2();
      *strongest = power.maxCoeff();
      for (int i = 0; i < g; ++i) {
        const double m = power[i];
        if (m >= power[(i + g - 1) % g] && m > power[(i + 1) % g]) {
          peaks->push_back({i, m});
        }
      }
      return;
    }
    const auto wrap = [g](int i) { return ((i % g) + g) % g; };
    const auto power_at = [&](int i) { return PowerAt(x, wrap(i)); };
    const int s = coarse_step_;
    const int coarse = static_cast<int>(coarse_kernel_.rows());
    const Eigen::VectorXd sampled = (coarse_kernel_ * x).cwiseAbs2();
    *strongest = 0;
    const auto add = [&](int index, double power) {
      index = wrap(index);
      for (const Peak& p : *peaks) {
        if (p.index == index) return;  // reached from two coarse maxima
      }
      peaks->push_back({index, power});
      *strongest = std::max(*strongest, power);
    };
    for (int k = 0; k < coarse; ++k) {
      const double m = sampled[k];
      if (!(m >= sampled[(k + coarse - 1) % coarse] &&
            m >= sampled[(k + 1) % coarse])) {
        continue;
      }
      const int centre = k * s;
      // First i in [centre - s, centre + s) with |x_i| > |x_{i+1}|.
      int lo = centre - s;
      int hi = centre + s;
      while (lo < hi) {
        const int mid = lo + (hi - lo) / 2;
        if (power_at(mid) > power_at(mid + 1)) {
          hi = mid;
        } else {
          lo = mid + 1;
        }
      }
      const double top = power_at(lo);
      if (top >= power_at(lo - 1) && top > power_at(lo + 1)) {
        add(lo, top);
        continue;
      }
      const int half = kWindowCoarseCells * s;
      std::vector<double> values(2 * half + 1);
      for (int j = 0; j <= 2 * half; ++j)
        values[j] = power_at(centre - half + j);
      for (int j = 1; j < 2 * half; ++j) {
        if (values[j] >= values[j - 1] && values[j] > values[j + 1]) {
          add(centre - half + j, values[j]);
        }
      }
    }
    std::sort(peaks->begin(), peaks->end(), [](const Peak& a, const Peak& b) {
      return a.index < b.index;
    });
  }

  FrequencyPlan plan_;
  IdftOptions options_;
  int grid_size_ = 0;
  int coarse_step_ = 0;  // fine bins per coarse point
  double period_s_ = 0;
  double step_s_ = 0;
  int min_separation_bins_ = 0;
  // grid x N, row-major: the coarse-to-fine search reads single rows.
  Eigen::Matrix<Complex, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>
      kernel_;
  // Its rows 0, coarse_step_, 2 coarse_step_, ...: the coarse pass is one
  // product. Empty when the search evaluates the whole grid.
  Eigen::MatrixXcd coarse_kernel_;
};

}  // namespace

StatusOr<std::unique_ptr<Estimator>> MakeIdftEstimator(
    const FrequencyPlan& plan, const IdftOptions& options) {
  if (!std::isfinite(options.lambda) || options.lambda < 1) {
    return InvalidArgument("idft: lambda " + std::to_string(options.lambda) +
                           " must be finite and >= 1");
  }
  if (options.lambda * plan.size() > 1e7) {
    return InvalidArgument("idft: lambda " + std::to_string(options.lambda) +
                           " gives a grid larger than 10^7 points");
  }
  if (!std::isfinite(options.min_separation_m) ||
      options.min_separation_m < 0) {
    return InvalidArgument("idft: min_separation_m " +
                           std::to_string(options.min_separation_m) +
                           " must be finite and >= 0");
  }
  if (!(options.relative_peak_threshold >= 0 &&
        options.relative_peak_threshold < 1)) {
    return InvalidArgument("idft: relative_peak_threshold must be in [0, 1)");
  }
  return std::unique_ptr<Estimator>(new IdftEstimator(plan, options));
}

}  // namespace tof
