#include "tof/idft_estimator.h"

#include <algorithm>
#include <cmath>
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
    grid_size_ = std::max(1, static_cast<int>(std::lround(options_.lambda * n)));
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
    const Eigen::VectorXd magnitude = (kernel_ * x).cwiseAbs();
    const double strongest = magnitude.maxCoeff();
    if (!(strongest > 0)) {
      out->residual = 0.0;
      return Status::Ok();
    }
    // Local maxima of |x_n| on the circular grid, strongest first.
    std::vector<int> peaks;
    const int g = grid_size_;
    for (int i = 0; i < g; ++i) {
      const double m = magnitude[i];
      if (m < options_.relative_peak_threshold * strongest) continue;
      const double left = magnitude[(i + g - 1) % g];
      const double right = magnitude[(i + 1) % g];
      if (m >= left && m > right) peaks.push_back(i);
    }
    std::sort(peaks.begin(), peaks.end(),
              [&](int a, int b) { return magnitude[a] > magnitude[b]; });
    std::vector<int> chosen;
    for (int p : peaks) {
      if (static_cast<int>(chosen.size()) == max_paths) break;
      bool far_enough = true;
      for (int q : chosen) {
        const int d = std::abs(p - q);
        if (std::min(d, g - d) < min_separation_bins_) {
          far_enough = false;
          break;
        }
      }
      if (far_enough) chosen.push_back(p);
    }
    out->count = static_cast<int>(chosen.size());
    for (int k = 0; k < out->count; ++k) {
      out->depth_m[k] = DelayToDepth(chosen[k] * step_s_);
      out->amplitude[k] = magnitude[chosen[k]];
    }
    SortPathsByDepth(out);
    internal::FitAmplitudes(plan_, x, /*set_amplitudes=*/false, out);
    return Status::Ok();
  }

 private:
  FrequencyPlan plan_;
  IdftOptions options_;
  int grid_size_ = 0;
  double period_s_ = 0;
  double step_s_ = 0;
  int min_separation_bins_ = 0;
  PhasorMatrix kernel_;  // grid x N
};

}  // namespace

StatusOr<std::unique_ptr<Estimator>> MakeIdftEstimator(
    const FrequencyPlan& plan,
    const IdftOptions& options) {
  if (!std::isfinite(options.lambda) || options.lambda < 1) {
    return InvalidArgument("idft: lambda " + std::to_string(options.lambda) +
                           " must be finite and >= 1");
  }
  if (options.lambda * plan.size() > 1e7) {
    return InvalidArgument("idft: lambda " + std::to_string(options.lambda) +
                           " gives a grid larger than 10^7 points");
  }
  if (!std::isfinite(options.min_separation_m) || options.min_separation_m < 0) {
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
