#include "tof/baseline_estimator.h"

#include <cmath>

#include "estimator_support.h"
#include "tof/units.h"

namespace tof {
namespace {

class BaselineEstimator final : public Estimator {
 public:
  explicit BaselineEstimator(FrequencyPlan plan) : plan_(std::move(plan)) {}

  std::string_view name() const override { return "baseline"; }
  int max_supported_paths() const override { return 1; }

  Status Estimate(const Eigen::Ref<const PhasorVector>& x,
                  int max_paths,
                  PixelPaths* out) const override {
    TOF_RETURN_IF_ERROR(
        internal::CheckEstimateInput(name(), x, plan_.size(), max_paths, 1));
    *out = PixelPaths{};
    const Complex x0 = x[0];  // lowest harmonic: plan order is increasing
    if (std::abs(x0) == 0) {
      out->residual = x.norm() > 0 ? 1.0 : 0.0;
      return Status::Ok();
    }
    // X = a exp(-j w t)  ->  phase w t = -arg(X)  (eq. 2 / eq. 7).
    const double w = plan_.angular_frequency(0);
    const double period = 1.0 / plan_.frequency_hz(0);
    const double t = internal::WrapDelay(-std::arg(x0) / w, period);
    out->count = 1;
    out->depth_m[0] = DelayToDepth(t);
    out->amplitude[0] = std::abs(x0);
    internal::FitAmplitudes(plan_, x, /*set_amplitudes=*/false, out);
    return Status::Ok();
  }

 private:
  FrequencyPlan plan_;
};

}  // namespace

StatusOr<std::unique_ptr<Estimator>> MakeBaselineEstimator(
    const FrequencyPlan& plan) {
  return std::unique_ptr<Estimator>(new BaselineEstimator(plan));
}

}  // namespace tof
