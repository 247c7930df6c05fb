#include "tof/client/simulated_camera.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "tof/wire/raw_frame_codec.h"

namespace tof::client {
namespace {

// The sensor model's ADC output as integer codes of type Code. The model
// yields integral values in the code range; anything else would be
// silently changed by the conversion, so it is an error.
template <typename Code>
Status ToCodes(const std::vector<float>& samples,
               const char* type_name,
               std::vector<Code>* codes) {
  constexpr float kMin = static_cast<float>(std::numeric_limits<Code>::min());
  constexpr float kMax = static_cast<float>(std::numeric_limits<Code>::max());
  codes->resize(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const float v = samples[i];
    if (!(v >= kMin && v <= kMax) || v != std::nearbyint(v)) {
      return Internal("--sample-type " + std::string(type_name) + ": sample " +
                      std::to_string(i) + " = " + std::to_string(v) +
                      " is not a 16-bit ADC code");
    }
    (*codes)[i] = static_cast<Code>(v);
  }
  return Status::Ok();
}

}  // namespace

Status ValidateSimulationOptions(const SimulationOptions& o) {
  const auto& names = sim::BuiltinSceneNames();
  if (std::find(names.begin(), names.end(), o.scene) == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    return InvalidArgument("--scene '" + o.scene +
                           "' is unknown (known: " + known + ")");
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
  if (o.sample_type != "float32" && o.sample_type != "uint16" &&
      o.sample_type != "int16") {
    return InvalidArgument("--sample-type '" + o.sample_type +
                           "' is not one of float32, uint16, int16");
  }
  if (o.sample_type == "uint16" &&
      (o.noise != "sensor" || std::isfinite(o.snr_db) ||
       o.layout != "four-tap")) {
    return InvalidArgument(
        "--sample-type uint16 sends the sensor's ADC codes: it needs --noise "
        "sensor (no --snr-db) and --layout four-tap");
  }
  if (o.sample_type == "int16" &&
      (o.noise != "sensor" || std::isfinite(o.snr_db) ||
       o.layout != "differential")) {
    return InvalidArgument(
        "--sample-type int16 sends the sensor's signed differential ADC "
        "codes: it needs --noise sensor (no --snr-db) and --layout "
        "differential");
  }
  StatusOr<SampleLayout> layout = sim::ParseLayout(o.layout);
  if (!layout.ok())
    return InvalidArgument("--layout: " + layout.status().message());
  sim::SensorConfig config;
  config.rows = o.rows;
  config.cols = o.cols;
  config.pulse_width_s = o.pulse_width_s;
  config.layout = *layout;
  Status valid = config.Validate();
  if (!valid.ok())
    return InvalidArgument("sensor (--rows/--cols/--pulse-width-s): " +
                           valid.message());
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
      o.correlation == "ideal" ? StatusOr<sim::CorrelationModel>(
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
  return SimulatedCamera(
      options, std::move(*sensor), std::move(*scene), std::move(*clean));
}

Status SimulatedCamera::RenderFrame(std::uint64_t index,
                                    double frame_rate_hz,
                                    tof::v1::RawFrame* out) const {
  std::vector<float> samples;
  TOF_RETURN_IF_ERROR(sensor_.Finish(clean_, index, &samples));
  RawFrameView view{sensor_.config().rows,
                    sensor_.config().cols,
                    sensor_.config().layout,
                    samples};
  std::vector<std::uint16_t> codes;
  std::vector<std::int16_t> signed_codes;
  if (options_.sample_type == "uint16") {
    TOF_RETURN_IF_ERROR(ToCodes(samples, "uint16", &codes));
    view.samples = {};
    view.codes = codes;
  } else if (options_.sample_type == "int16") {
    TOF_RETURN_IF_ERROR(ToCodes(samples, "int16", &signed_codes));
    view.samples = {};
    view.signed_codes = signed_codes;
  }
  const std::int64_t capture_time_ns =
      frame_rate_hz > 0
          ? static_cast<std::int64_t>(std::llround(index * 1e9 / frame_rate_hz))
          : 0;
  return wire::RawFrameToProto(view, index, capture_time_ns, out);
}

}  // namespace tof::client
