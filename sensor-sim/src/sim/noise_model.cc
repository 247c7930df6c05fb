#include "tof/sim/noise_model.h"

#include <cmath>
#include <string>

namespace tof::sim {
namespace {

Status NonNegative(const char* field, double v) {
  if (!std::isfinite(v) || v < 0.0) {
    return InvalidArgument(std::string(field) + " " + std::to_string(v) +
                           " must be finite and >= 0");
  }
  return Status::Ok();
}

}  // namespace

NoiseConfig NoiseConfig::Ideal() {
  NoiseConfig n;
  n.shot_noise = false;
  n.read_noise_electrons = 0.0;
  n.ambient_rate_e_per_s = 0.0;
  n.dark_rate_e_per_s = 0.0;
  n.full_well_electrons = 0.0;
  n.prnu_sigma = 0.0;
  n.dsnu_sigma_electrons = 0.0;
  n.output_units = OutputUnits::kElectrons;
  return n;
}

NoiseConfig NoiseConfig::TargetSnr(double snr_db, std::uint64_t seed) {
  NoiseConfig n = Ideal();
  n.target_snr_db = snr_db;
  n.seed = seed;
  return n;
}

double NoiseConfig::EffectiveAdcGain() const {
  if (adc_gain_e_per_code > 0.0) return adc_gain_e_per_code;
  const double top = std::ldexp(1.0, adc_bits) - 1.0;
  return full_well_electrons > 0.0 ? full_well_electrons / top : 1.0;
}

Status NoiseConfig::Validate() const {
  TOF_RETURN_IF_ERROR(
      NonNegative("read_noise_electrons", read_noise_electrons));
  TOF_RETURN_IF_ERROR(
      NonNegative("ambient_rate_e_per_s", ambient_rate_e_per_s));
  TOF_RETURN_IF_ERROR(NonNegative("dark_rate_e_per_s", dark_rate_e_per_s));
  TOF_RETURN_IF_ERROR(NonNegative("full_well_electrons", full_well_electrons));
  TOF_RETURN_IF_ERROR(NonNegative("prnu_sigma", prnu_sigma));
  TOF_RETURN_IF_ERROR(
      NonNegative("dsnu_sigma_electrons", dsnu_sigma_electrons));
  TOF_RETURN_IF_ERROR(NonNegative("adc_gain_e_per_code", adc_gain_e_per_code));
  if (output_units == OutputUnits::kAdcCodes) {
    if (adc_bits < 1 || adc_bits > 24) {
      return InvalidArgument("adc_bits " + std::to_string(adc_bits) +
                             " outside [1, 24]");
    }
    if (adc_gain_e_per_code == 0.0 && full_well_electrons == 0.0) {
      return InvalidArgument(
          "ADC output needs adc_gain_e_per_code > 0 or a full well to derive "
          "it from");
    }
  }
  if (std::isinf(target_snr_db)) {
    return InvalidArgument("target_snr_db must be finite (NaN = off)");
  }
  return Status::Ok();
}

}  // namespace tof::sim
