#include "tof/client/simulated_camera.h"

#include <algorithm>
#include <cmath>

#include "tof/wire/raw_frame_codec.h"

namespace tof::client {

Status ValidateSimulationOptions(const SimulationOptions& o) {
  const auto& names = sim::BuiltinSceneNames();
  if (std::find(names.begin(), names.end(), o.scene) == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    return InvalidArgument("--scene '" + o.scene + "' is unknown (known: " +
                           known + ")");
  }
  if (o.correlation != "ideal" && o.correlation != "finite-pulse" &&
      o.correlation != "distorted" && o.correlation != "realistic") {
    return InvalidArgument(
        "--correlation '" + o.correlation +
        "' is not one of ideal, finite-pulse, distorted, realistic");
  }
  if (o.noise != "sensor" && o.noise != "ideal") {
    return InvalidArgument("--noise '" + o.noise +
                           "' is not one of sensor, ideal");
  }
  if (std::isinf(o.snr_db)) {
    return InvalidArgument("--snr-db must be finite");
  }
  StatusOr<SampleLayout> layout = sim::ParseLayout(o.layout);
  if (!layout.ok()) return InvalidArgument("--layout: " + layout.status().message());
  sim::SensorConfig config;
  config.rows = o.rows;
  config.cols = o.cols;
  config.pulse_width_s = o.pulse_width_s;
  config.layout = *layout;
  Status valid = config.Validate();
  if (!valid.ok()) return InvalidArgument("sensor (--rows/--cols/--pulse-width-s): " + valid.message());
  return Status::Ok();
}

StatusOr<sim::SensorModel> MakeSensorModel(const SimulationOptions& o) {
  TOF_RETURN_IF_ERROR(ValidateSimulationOptions(o));
  sim::SensorConfig config;
  config.rows = o.rows;
  config.cols = o.cols;
  config.pulse_width_s = o.pulse_width_s;
  config.layout = *sim::ParseLayout(o.layout);
  StatusOr<sim::CorrelationModel> correlation =
      o.correlation == "ideal"
          ? StatusOr<sim::CorrelationModel>(
                sim::CorrelationModel::Ideal(config.plan))
      : o.correlation == "finite-pulse"
          ? sim::CorrelationModel::FinitePulse(config.plan, o.pulse_width_s)
      : o.correlation == "realistic"
          ? sim::CorrelationModel::Realistic(config.plan, o.pulse_width_s)
          : sim::CorrelationModel::DefaultDistorted(config.plan,
                                                    o.pulse_width_s);
  if (!correlation.ok()) return correlation.status();
  sim::NoiseConfig noise;
  if (std::isfinite(o.snr_db)) {
    noise = sim::NoiseConfig::TargetSnr(o.snr_db, o.seed);
  } else if (o.noise == "ideal") {
    noise = sim::NoiseConfig::Ideal();
    noise.seed = o.seed;
  } else {
    noise.seed = o.seed;
  }
  return sim::SensorModel::Create(config, std::move(*correlation), noise);
}

StatusOr<SimulatedCamera> SimulatedCamera::Create(
    const SimulationOptions& options) {
  StatusOr<sim::SensorModel> sensor = MakeSensorModel(options);
  if (!sensor.ok()) return sensor.status();
  sim::SceneOptions scene_options;
  scene_options.macro_rows = sensor->config().macro_rows();
  scene_options.macro_cols = sensor->config().macro_cols();
  scene_options.base_frequency_hz = sensor->config().base_frequency_hz();
  StatusOr<sim::Scene> scene =
      sim::MakeBuiltinScene(options.scene, scene_options);
  if (!scene.ok()) return scene.status();
  StatusOr<sim::CleanFrame> clean = sensor->RenderClean(*scene);
  if (!clean.ok()) return clean.status();
  return SimulatedCamera(options, std::move(*sensor), std::move(*scene),
                         std::move(*clean));
}

Status SimulatedCamera::RenderFrame(std::uint64_t index,
                                    double frame_rate_hz,
                                    tof::v1::RawFrame* out) const {
  std::vector<float> samples;
  TOF_RETURN_IF_ERROR(sensor_.Finish(clean_, index, &samples));
  const RawFrameView view{sensor_.config().rows, sensor_.config().cols,
                          sensor_.config().layout, samples};
  const std::int64_t capture_time_ns =
      frame_rate_hz > 0
          ? static_cast<std::int64_t>(std::llround(index * 1e9 / frame_rate_hz))
          : 0;
  return wire::RawFrameToProto(view, index, capture_time_ns, out);
}

}  // namespace tof::client
