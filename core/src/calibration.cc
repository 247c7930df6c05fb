#include "tof/calibration.h"

#include <cmath>
#include <string>

#include "tof/irf_calibration.h"
#include "tof/self_compensation.h"

namespace tof {

Status ValidateCalibration(const CalibrationData& calibration) {
  const int n = calibration.plan.size();
  const std::string where = "calibration '" + calibration.id + "' v" +
                            std::to_string(calibration.version) + ": ";
  if (calibration.irf_gains.size() > 0) {
    Status s = ValidateIrfGains(calibration.irf_gains, n);
    if (!s.ok()) return InvalidArgument(where + "irf_gains: " + s.message());
  }
  if (calibration.compensation.size() > 0) {
    Status s = ValidateCompensation(calibration.compensation,
                                    n,
                                    /*invertible=*/true);
    if (!s.ok()) return InvalidArgument(where + "compensation: " + s.message());
  }
  if (calibration.pdf_compensation.size() > 0) {
    Status s = ValidateCompensation(calibration.pdf_compensation,
                                    n,
                                    /*invertible=*/false);
    if (!s.ok()) {
      return InvalidArgument(where + "pdf_compensation: " + s.message());
    }
  }
  if (calibration.depth_pdf.size() != calibration.depth_pdf_m.size()) {
    return InvalidArgument(
        where + "depth_pdf has " +
        std::to_string(calibration.depth_pdf.size()) + " values for " +
        std::to_string(calibration.depth_pdf_m.size()) + " depths");
  }
  for (std::size_t k = 0; k < calibration.depth_pdf.size(); ++k) {
    if (!std::isfinite(calibration.depth_pdf[k]) ||
        calibration.depth_pdf[k] < 0 ||
        !std::isfinite(calibration.depth_pdf_m[k])) {
      return InvalidArgument(where + "depth_pdf entry " + std::to_string(k) +
                             " must be finite and >= 0");
    }
  }
  return Status::Ok();
}

}  // namespace tof
