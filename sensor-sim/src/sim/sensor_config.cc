#include "tof/sim/sensor_config.h"

#include <cmath>
#include <string>

namespace tof::sim {
namespace {

bool PositiveFinite(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

Status SensorConfig::Validate() const {
  if (rows < 1 || rows > kMaxSensorDimension) {
    return InvalidArgument("rows " + std::to_string(rows) + " outside [1, " +
                           std::to_string(kMaxSensorDimension) + "]");
  }
  if (cols < 1 || cols > kMaxSensorDimension) {
    return InvalidArgument("cols " + std::to_string(cols) + " outside [1, " +
                           std::to_string(kMaxSensorDimension) + "]");
  }
  if (rows % tile.height() != 0) {
    return InvalidArgument("rows " + std::to_string(rows) +
                           " is not a multiple of the tile height " +
                           std::to_string(tile.height()));
  }
  if (cols % tile.width() != 0) {
    return InvalidArgument("cols " + std::to_string(cols) +
                           " is not a multiple of the tile width " +
                           std::to_string(tile.width()));
  }
  Status tile_status = tile.Validate(plan);
  if (!tile_status.ok()) {
    return InvalidArgument("tile does not match the frequency plan: " +
                           tile_status.message());
  }
  if (!PositiveFinite(exposure_s)) {
    return InvalidArgument("exposure_s " + std::to_string(exposure_s) +
                           " must be positive and finite");
  }
  if (!PositiveFinite(signal_rate_e_per_s)) {
    return InvalidArgument("signal_rate_e_per_s " +
                           std::to_string(signal_rate_e_per_s) +
                           " must be positive and finite");
  }
  if (!std::isfinite(pulse_width_s) || pulse_width_s < 0.0 ||
      pulse_width_s >= period_s()) {
    return InvalidArgument(
        "pulse_width_s " + std::to_string(pulse_width_s) +
        " must be in [0, 1/f0 = " + std::to_string(period_s()) + " s)");
  }
  return Status::Ok();
}

const char* LayoutName(SampleLayout layout) {
  return layout == SampleLayout::kFourTap ? "four-tap" : "differential";
}

StatusOr<SampleLayout> ParseLayout(const std::string& name) {
  if (name == "four-tap") return SampleLayout::kFourTap;
  if (name == "differential") return SampleLayout::kDifferential;
  return InvalidArgument("unknown sample layout '" + name +
                         "' (known: four-tap, differential)");
}

}  // namespace tof::sim
