#include "tof/irf_calibration.h"

#include <cmath>
#include <string>

#include "short_number.h"
#include "tof/units.h"

namespace tof {

StatusOr<PhasorVector> MeasureIrfGains(const Eigen::Ref<const PhasorVector>& x,
                                       const FrequencyPlan& plan,
                                       double reference_depth_m,
                                       double reference_amplitude) {
  if (x.size() != plan.size()) {
    return InvalidArgument("irf: reference has " + std::to_string(x.size()) +
                           " coefficients, plan has " +
                           std::to_string(plan.size()));
  }
  if (!(reference_amplitude > 0) || !std::isfinite(reference_amplitude)) {
    return InvalidArgument("irf: reference amplitude must be finite and > 0");
  }
  if (!(reference_depth_m >= 0 &&
        reference_depth_m < plan.unambiguous_range_m())) {
    return InvalidArgument("irf: reference depth " +
                           std::to_string(reference_depth_m) +
                           " m is outside [0, unambiguous range)");
  }
  const double t = DepthToDelay(reference_depth_m);
  PhasorVector gains(plan.size());
  for (int l = 0; l < plan.size(); ++l) {
    gains[l] = x[l] / (reference_amplitude *
                       std::polar(1.0, -plan.angular_frequency(l) * t));
  }
  TOF_RETURN_IF_ERROR(ValidateIrfGains(gains, plan.size()));
  return gains;
}

Status ValidateIrfGains(const PhasorVector& gains, int frequency_count) {
  if (gains.size() != frequency_count) {
    return InvalidArgument("irf: " + std::to_string(gains.size()) +
                           " gains for " + std::to_string(frequency_count) +
                           " frequencies");
  }
  for (int l = 0; l < gains.size(); ++l) {
    if (!std::isfinite(gains[l].real()) || !std::isfinite(gains[l].imag())) {
      return InvalidArgument("irf: gain " + std::to_string(l) +
                             " is not finite");
    }
    if (std::abs(gains[l]) < kMinIrfGainMagnitude) {
      return InvalidArgument(
          "irf: gain " + std::to_string(l) + " has magnitude " +
          internal::ShortNumber(std::abs(gains[l])) + ", below " +
          internal::ShortNumber(kMinIrfGainMagnitude) +
          " (singular calibration)");
    }
  }
  return Status::Ok();
}

Status ApplyIrfGains(const PhasorVector& gains, PhasorCube* cube) {
  TOF_RETURN_IF_ERROR(ValidateIrfGains(gains, cube->frequency_count()));
  const PhasorVector inverse = gains.cwiseInverse();
  cube->data = inverse.asDiagonal() * cube->data;
  return Status::Ok();
}

}  // namespace tof
