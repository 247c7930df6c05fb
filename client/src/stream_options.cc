#include "tof/client/stream_options.h"

#include <algorithm>

#include "tof/wire/enums.h"
#include "tof/wire/stream_config.h"

namespace tof::client {

StatusOr<std::vector<Refinement>> ParseRefinementList(std::string_view list) {
  std::vector<Refinement> out;
  if (list.empty()) return out;
  // Every comma separates two entries, so "sc," has an empty second entry.
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = list.find(',', begin);
    const std::string_view item =
        list.substr(begin,
                    comma == std::string_view::npos ? std::string_view::npos
                                                    : comma - begin);
    if (item.empty()) {
      return InvalidArgument("--refine: empty entry (write e.g. 'irf,sc')");
    }
    StatusOr<Refinement> r = ParseRefinement(item);
    if (!r.ok()) {
      return InvalidArgument("--refine: '" + std::string(item) +
                             "' is not one of irf, sc, pdf-sc, cadzow, polish");
    }
    if (std::find(out.begin(), out.end(), *r) != out.end()) {
      return InvalidArgument("--refine: '" + std::string(item) +
                             "' appears twice");
    }
    out.push_back(*r);
    if (comma == std::string_view::npos) break;
    begin = comma + 1;
  }
  return out;
}

StatusOr<tof::v1::StreamConfig> MakeStreamConfig(
    const ReconstructionOptions& options,
    const sim::SensorConfig& sensor,
    const std::string& sensor_id) {
  StatusOr<Method> method = ParseMethod(options.method);
  if (!method.ok()) {
    return InvalidArgument("--method '" + options.method +
                           "' is not one of baseline, idft, matrix-pencil");
  }
  StatusOr<std::vector<Refinement>> refinements =
      ParseRefinementList(options.refine);
  if (!refinements.ok()) return refinements.status();
  if (options.max_paths < 1) {
    return InvalidArgument("--max-paths " + std::to_string(options.max_paths) +
                           " must be >= 1");
  }

  tof::v1::StreamConfig config;
  tof::v1::SensorGeometry* geometry = config.mutable_sensor();
  geometry->set_rows(sensor.rows);
  geometry->set_cols(sensor.cols);
  geometry->set_layout(wire::SampleLayoutToProto(sensor.layout));
  geometry->set_sensor_id(sensor_id);
  wire::MosaicTileToProto(sensor.tile, geometry->mutable_tile());
  wire::FrequencyPlanToProto(sensor.plan, config.mutable_frequency_plan());
  config.set_method(wire::MethodToProto(*method));
  config.set_max_paths(static_cast<std::uint32_t>(options.max_paths));
  for (Refinement r : *refinements) {
    config.add_refinements(wire::RefinementToProto(r));
  }
  config.set_calibration_id(options.calibration_id);
  config.set_calibration_version(options.calibration_version);
  config.set_estimate_path_count(options.estimate_path_count &&
                                 *method == Method::kMatrixPencil);
  config.set_path_count_threshold(options.path_count_threshold);
  config.set_idft_lambda(options.idft_lambda);
  config.set_min_separation_m(options.min_separation_m);
  config.set_cadzow_iterations(
      static_cast<std::uint32_t>(std::max(0, options.cadzow_iterations)));
  config.set_max_in_flight(options.max_in_flight);
  // Only the polish flags given: an absent field keeps the server's default.
  if (options.polish_iterations) {
    config.mutable_polish()->set_max_iterations(*options.polish_iterations);
  }
  if (options.polish_tolerance_m) {
    config.mutable_polish()->set_depth_tolerance_m(*options.polish_tolerance_m);
  }
  if (options.polish_restarts) {
    config.mutable_polish()->set_residual_restarts(*options.polish_restarts);
  }
  if (options.polish_tolerance_sigma) {
    config.mutable_polish()->set_depth_tolerance_sigma(
        *options.polish_tolerance_sigma);
  }
  if (options.polish_restart_coherence) {
    config.mutable_polish()->set_restart_coherence(
        *options.polish_restart_coherence);
  }

  StatusOr<wire::StreamSettings> settings =
      wire::StreamSettingsFromProto(config, "config");
  if (!settings.ok()) {
    return InvalidArgument("stream configuration rejected: " +
                           settings.status().message());
  }
  if (options.cadzow_iterations < 0) {
    return InvalidArgument("--cadzow-iterations must be >= 0");
  }
  return config;
}

}  // namespace tof::client
