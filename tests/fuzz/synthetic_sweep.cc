#include "synthetic_sweep.h"

#include <cmath>
#include <complex>
#include <vector>

#include "tof/phasor_cube.h"
#include "tof/units.h"
#include "tof/wire/array_codec.h"
#include "tof/wire/stream_config.h"

namespace tof::fuzz {

v1::BuildFromSweepRequest SyntheticSweepRequest(const FrequencyPlan& plan,
                                                const std::string& id,
                                                int steps) {
  const int n = plan.size();
  const double period_s = DepthToDelay(plan.unambiguous_range_m());
  std::vector<double> delays_s(steps);
  std::vector<double> pdf(steps);
  double pdf_sum = 0;
  for (int k = 0; k < steps; ++k) {
    delays_s[k] = period_s * k / steps;
    const double x = static_cast<double>(k) / steps;
    pdf[k] = 0.05 + std::exp(-std::pow((x - 0.1) / 0.05, 2)) +
             0.5 * std::exp(-std::pow((x - 0.3) / 0.08, 2));
    pdf_sum += pdf[k];
  }
  for (double& p : pdf) p /= pdf_sum;
  PhasorMatrix measured(n, steps);
  PhasorVector gains(n);
  for (int l = 0; l < n; ++l) {
    gains(l) = std::polar(1.0 - 0.02 * l / n, 0.05 * l);
    const std::complex<double> distortion = std::polar(0.03, 0.4);
    const double w = plan.angular_frequency(l);
    for (int k = 0; k < steps; ++k) {
      measured(l, k) = gains(l) * std::polar(1.0, -w * delays_s[k]) +
                       distortion * std::polar(1.0, -2.0 * w * delays_s[k]);
    }
  }
  v1::BuildFromSweepRequest request;
  request.set_id(id);
  request.set_sensor_id("fuzz-sensor");
  wire::FrequencyPlanToProto(plan, request.mutable_frequency_plan());
  (void)wire::PackFloat64(delays_s,
                          {static_cast<std::uint64_t>(steps)},
                          request.mutable_delays_s());
  wire::PackPhasorMatrix(measured, request.mutable_measured());
  request.set_kind(v1::COMPENSATION_KIND_BOTH);
  (void)wire::PackFloat64(
      pdf, {static_cast<std::uint64_t>(steps)}, request.mutable_depth_pdf());
  wire::PackPhasorVector(gains, request.mutable_irf_gains());
  (*request.mutable_metadata())["source"] = "tests/fuzz synthetic sweep";
  return request;
}

}  // namespace tof::fuzz
