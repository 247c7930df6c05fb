#include "tof/wire/stream_config.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <memory>
#include <set>

#include "tof/path_count.h"
#include "tof/path_polish.h"
#include "tof/units.h"
#include "tof/wire/calibration_codec.h"
#include "tof/wire/enums.h"

namespace tof::wire {
namespace {

std::string Join(std::string_view a, std::string_view b) {
  return std::string(a) + "." + std::string(b);
}

std::string Num(double v) {
  // Small and large magnitudes in exponent form ("1e-07", "1e+300"), which
  // fixed notation would round to 0 or spell out in hundreds of digits.
  if (v != 0.0 && (std::fabs(v) < 1e-3 || std::fabs(v) >= 1e15)) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%g", v);
    return buffer;
  }
  std::string s = std::to_string(v);
  // Trim "1000.000000" to "1000".
  if (s.find('.') != std::string::npos) {
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
  }
  return s;
}

Status Field(std::string_view field, const std::string& what) {
  return InvalidArgument(std::string(field) + ": " + what);
}

// Polishing options: the library defaults, each replaced by the field of
// `in` that is present. A present field must be within the wire's cap, and
// the options with it changed must pass ValidatePolishOptions (the library's
// own ranges); the fields are applied one at a time, so a failure is that
// field's and the error names it (`field`.<name>).
StatusOr<PolishOptions> PolishOptionsFromProto(const v1::PolishSettings& in,
                                               std::string_view field) {
  PolishOptions options;
  const auto apply = [&](const char* name,
                         bool within_cap,
                         const std::string& value,
                         const std::string& range,
                         const auto& set) -> Status {
    const Status bad = Field(Join(field, name), value + " is not " + range);
    if (!within_cap) return bad;
    PolishOptions candidate = options;
    set(candidate);
    if (!ValidatePolishOptions(candidate).ok()) return bad;
    options = candidate;
    return Status::Ok();
  };
  if (in.has_max_iterations()) {
    const std::uint32_t v = in.max_iterations();
    TOF_RETURN_IF_ERROR(apply(
        "max_iterations",
        v <= static_cast<std::uint32_t>(kMaxPolishIterations),
        std::to_string(v),
        "in [1, " + std::to_string(kMaxPolishIterations) + "]",
        [v](PolishOptions& o) { o.max_iterations = static_cast<int>(v); }));
  }
  if (in.has_depth_tolerance_m()) {
    const double v = in.depth_tolerance_m();
    TOF_RETURN_IF_ERROR(
        apply("depth_tolerance_m",
              true,
              Num(v),
              "a finite tolerance >= 0 m",
              [v](PolishOptions& o) { o.depth_tolerance_m = v; }));
  }
  if (in.has_residual_restarts()) {
    const std::uint32_t v = in.residual_restarts();
    TOF_RETURN_IF_ERROR(apply(
        "residual_restarts",
        v <= static_cast<std::uint32_t>(kMaxPolishRestarts),
        std::to_string(v),
        "in [0, " + std::to_string(kMaxPolishRestarts) + "]",
        [v](PolishOptions& o) { o.residual_restarts = static_cast<int>(v); }));
  }
  if (in.has_restart_coherence()) {
    const double v = in.restart_coherence();
    TOF_RETURN_IF_ERROR(apply(
        "restart_coherence", true, Num(v), "in [0, 1)", [v](PolishOptions& o) {
          o.restart_coherence = v;
        }));
  }
  if (in.has_depth_tolerance_sigma()) {
    const double v = in.depth_tolerance_sigma();
    TOF_RETURN_IF_ERROR(
        apply("depth_tolerance_sigma",
              true,
              Num(v),
              "a finite share of the standard error >= 0",
              [v](PolishOptions& o) { o.depth_tolerance_sigma = v; }));
  }
  return options;
}

bool HasAnyPolishSetting(const v1::PolishSettings& in) {
  return in.has_max_iterations() || in.has_depth_tolerance_m() ||
         in.has_residual_restarts() || in.has_restart_coherence() ||
         in.has_depth_tolerance_sigma();
}

void PolishOptionsToProto(const PolishOptions& options,
                          v1::PolishSettings* out) {
  out->Clear();
  out->set_max_iterations(static_cast<std::uint32_t>(options.max_iterations));
  out->set_depth_tolerance_m(options.depth_tolerance_m);
  out->set_residual_restarts(
      static_cast<std::uint32_t>(options.residual_restarts));
  out->set_restart_coherence(options.restart_coherence);
  out->set_depth_tolerance_sigma(options.depth_tolerance_sigma);
}

}  // namespace

bool StreamSettings::needs_calibration() const {
  for (Refinement r : pipeline.refinements) {
    if (RefinementNeedsCalibration(r)) return true;
  }
  return false;
}

StatusOr<FrequencyPlan> FrequencyPlanFromProto(const v1::FrequencyPlan& plan,
                                               std::string_view field) {
  double f0 = plan.base_frequency_hz();
  if (f0 == 0.0) f0 = kDefaultBaseFrequencyHz;
  if (!std::isfinite(f0) || f0 < kMinBaseFrequencyHz ||
      f0 > kMaxBaseFrequencyHz) {
    return Field(Join(field, "base_frequency_hz"),
                 Num(plan.base_frequency_hz()) + " Hz is not in [" +
                     Num(kMinBaseFrequencyHz) + ", " +
                     Num(kMaxBaseFrequencyHz) + "] Hz");
  }
  if (plan.harmonics_size() > kMaxHarmonicCount) {
    return Field(Join(field, "harmonics"),
                 std::to_string(plan.harmonics_size()) +
                     " entries exceed the limit of " +
                     std::to_string(kMaxHarmonicCount));
  }
  std::vector<int> harmonics;
  if (plan.harmonics_size() == 0) {
    harmonics = FrequencyPlan::Default().harmonics();
  } else {
    for (int i = 0; i < plan.harmonics_size(); ++i) {
      const std::uint32_t l = plan.harmonics(i);
      const std::string name =
          Join(field, "harmonics[" + std::to_string(i) + "]");
      if (l < 1 || l > static_cast<std::uint32_t>(kMaxHarmonicIndex)) {
        return Field(name,
                     std::to_string(l) + " is not in [1, " +
                         std::to_string(kMaxHarmonicIndex) + "]");
      }
      if (!harmonics.empty() && static_cast<int>(l) <= harmonics.back()) {
        return Field(name,
                     std::to_string(l) +
                         " is not greater than the previous harmonic " +
                         std::to_string(harmonics.back()) +
                         " (harmonics must be strictly increasing)");
      }
      harmonics.push_back(static_cast<int>(l));
    }
  }
  StatusOr<FrequencyPlan> result = FrequencyPlan::Create(f0, harmonics);
  if (!result.ok()) return Field(field, result.status().message());
  return result;
}

void FrequencyPlanToProto(const FrequencyPlan& plan, v1::FrequencyPlan* out) {
  out->Clear();
  out->set_base_frequency_hz(plan.base_frequency_hz());
  for (int l : plan.harmonics())
    out->add_harmonics(static_cast<std::uint32_t>(l));
}

StatusOr<MosaicTile> MosaicTileFromProto(const v1::MosaicTile& tile,
                                         const FrequencyPlan& plan,
                                         std::string_view field) {
  StatusOr<MosaicTile> result = InvalidArgument("unreachable");
  if (tile.height() == 0 && tile.width() == 0 && tile.harmonics_size() == 0) {
    const int n = plan.size();
    const int side = static_cast<int>(std::lround(std::sqrt(n)));
    if (side * side != n) {
      return Field(field,
                   "absent, and the plan's " + std::to_string(n) +
                       " harmonics do not fill a square tile; send "
                       "the tile explicitly");
    }
    result = MosaicTile::ForPlan(plan, side, side);
  } else {
    if (tile.height() < 1 || tile.height() > kMaxTileDimension) {
      return Field(Join(field, "height"),
                   std::to_string(tile.height()) + " is not in [1, " +
                       std::to_string(kMaxTileDimension) + "]");
    }
    if (tile.width() < 1 || tile.width() > kMaxTileDimension) {
      return Field(Join(field, "width"),
                   std::to_string(tile.width()) + " is not in [1, " +
                       std::to_string(kMaxTileDimension) + "]");
    }
    const std::uint32_t entries = tile.height() * tile.width();
    if (static_cast<std::uint32_t>(tile.harmonics_size()) != entries) {
      return Field(Join(field, "harmonics"),
                   "has " + std::to_string(tile.harmonics_size()) +
                       " entries, height * width = " + std::to_string(entries));
    }
    std::vector<int> harmonics;
    harmonics.reserve(entries);
    for (int i = 0; i < tile.harmonics_size(); ++i) {
      const std::uint32_t l = tile.harmonics(i);
      if (l < 1 || l > static_cast<std::uint32_t>(kMaxHarmonicIndex)) {
        return Field(Join(field, "harmonics[" + std::to_string(i) + "]"),
                     std::to_string(l) + " is not in [1, " +
                         std::to_string(kMaxHarmonicIndex) + "]");
      }
      harmonics.push_back(static_cast<int>(l));
    }
    result = MosaicTile::Create(static_cast<int>(tile.height()),
                                static_cast<int>(tile.width()),
                                std::move(harmonics));
  }
  if (!result.ok()) return Field(field, result.status().message());
  Status covers = result->Validate(plan);
  if (!covers.ok()) return Field(field, covers.message());
  return result;
}

void MosaicTileToProto(const MosaicTile& tile, v1::MosaicTile* out) {
  out->Clear();
  out->set_height(static_cast<std::uint32_t>(tile.height()));
  out->set_width(static_cast<std::uint32_t>(tile.width()));
  for (int l : tile.harmonics())
    out->add_harmonics(static_cast<std::uint32_t>(l));
}

StatusOr<StreamSettings> StreamSettingsFromProto(const v1::StreamConfig& config,
                                                 std::string_view field) {
  StreamSettings s;
  PipelineConfig& p = s.pipeline;
  const std::string sensor = Join(field, "sensor");

  // Geometry: layout, plan, tile, then the frame size in whole tiles.
  StatusOr<SampleLayout> layout =
      SampleLayoutFromProto(config.sensor().layout(), Join(sensor, "layout"));
  if (!layout.ok()) return layout.status();
  s.geometry.layout = *layout;
  s.geometry.sensor_id = config.sensor().sensor_id();

  StatusOr<FrequencyPlan> plan = FrequencyPlanFromProto(
      config.frequency_plan(), Join(field, "frequency_plan"));
  if (!plan.ok()) return plan.status();
  p.plan = std::move(plan).value();

  StatusOr<MosaicTile> tile =
      MosaicTileFromProto(config.sensor().tile(), p.plan, Join(sensor, "tile"));
  if (!tile.ok()) return tile.status();
  p.tile = std::move(tile).value();

  const struct {
    const char* name;
    std::uint32_t value;
    int tile;
    int* out;
  } dims[] = {
      {"rows", config.sensor().rows(), p.tile.height(), &s.geometry.rows},
      {"cols", config.sensor().cols(), p.tile.width(), &s.geometry.cols}};
  for (const auto& d : dims) {
    if (d.value < 1 ||
        d.value > static_cast<std::uint32_t>(kMaxSensorDimension)) {
      return Field(Join(sensor, d.name),
                   std::to_string(d.value) + " is not in [1, " +
                       std::to_string(kMaxSensorDimension) + "]");
    }
    if (d.value % static_cast<std::uint32_t>(d.tile) != 0) {
      return Field(Join(sensor, d.name),
                   std::to_string(d.value) +
                       " is not a multiple of the tile's " +
                       std::to_string(d.tile));
    }
    *d.out = static_cast<int>(d.value);
  }

  // Method and its options.
  StatusOr<Method> method =
      MethodFromProto(config.method(), Join(field, "method"));
  if (!method.ok()) return method.status();
  p.method = *method;

  const double lambda =
      config.idft_lambda() == 0.0 ? kDefaultIdftLambda : config.idft_lambda();
  if (!std::isfinite(lambda) || lambda < 1.0 || lambda > kMaxIdftLambda) {
    return Field(Join(field, "idft_lambda"),
                 Num(config.idft_lambda()) + " is not in [1, " +
                     Num(kMaxIdftLambda) + "]");
  }
  p.idft.lambda = lambda;

  // The IDFT's peak separation: a set value is checked for every method; the
  // default only where the IDFT uses it (at a high base frequency the
  // unambiguous range can be below the default 1 m).
  const double range = p.plan.unambiguous_range_m();
  const bool separation_default = config.min_separation_m() == 0.0;
  const double separation =
      separation_default ? kDefaultMinSeparationM : config.min_separation_m();
  if ((!separation_default || p.method == Method::kIdft) &&
      (!std::isfinite(separation) || separation < 0.0 || separation >= range)) {
    return Field(
        Join(field, "min_separation_m"),
        (separation_default ? "the default " + Num(separation) + " m (0 set)"
                            : Num(separation)) +
            " is not in [0, " + Num(range) +
            ") m, the plan's unambiguous range");
  }
  p.idft.min_separation_m = separation;

  if (config.estimate_path_count() && p.method != Method::kMatrixPencil) {
    return Field(Join(field, "estimate_path_count"),
                 "only supported by METHOD_MATRIX_PENCIL");
  }
  p.matrix_pencil.estimate_path_count = config.estimate_path_count();
  const double threshold = config.path_count_threshold() == 0.0
                               ? kDefaultPathCountThreshold
                               : config.path_count_threshold();
  if (!std::isfinite(threshold) || threshold <= 0.0 || threshold >= 1.0) {
    return Field(Join(field, "path_count_threshold"),
                 Num(config.path_count_threshold()) + " is not in (0, 1)");
  }
  p.matrix_pencil.path_count_threshold = threshold;

  // Refinements, in order. The rules on them, on max_paths and on the
  // method are the pipeline's (Pipeline::Check, below); the wire only
  // bounds what a client may ask for.
  p.max_paths =
      static_cast<int>(std::min<std::uint32_t>(config.max_paths(), INT_MAX));
  if (config.cadzow_iterations() >
      static_cast<std::uint32_t>(kMaxCadzowIterations)) {
    return Field(Join(field, "cadzow_iterations"),
                 std::to_string(config.cadzow_iterations()) +
                     " is not in [1, " + std::to_string(kMaxCadzowIterations) +
                     "]");
  }
  p.cadzow_iterations = config.cadzow_iterations() == 0
                            ? kDefaultCadzowIterations
                            : static_cast<int>(config.cadzow_iterations());
  for (int i = 0; i < config.refinements_size(); ++i) {
    const std::string name =
        Join(field, "refinements[" + std::to_string(i) + "]");
    StatusOr<Refinement> r = RefinementFromProto(config.refinements(i), name);
    if (!r.ok()) return r.status();
    p.refinements.push_back(*r);
  }
  const bool polishes = std::find(p.refinements.begin(),
                                  p.refinements.end(),
                                  Refinement::kPolish) != p.refinements.end();

  // Polishing options: only with the polish refinement, whose speed and
  // accuracy they set.
  const std::string polish = Join(field, "polish");
  if (polishes) {
    StatusOr<PolishOptions> options =
        PolishOptionsFromProto(config.polish(), polish);
    if (!options.ok()) return options.status();
    p.polish = *options;
  } else if (HasAnyPolishSetting(config.polish())) {
    return Field(polish,
                 "set, but " + Join(field, "refinements") +
                     " does not include polish (the settings would "
                     "have no effect)");
  }

  // The pipeline's own rules, its errors named after this config's fields.
  const Status checked = Pipeline::Check(p);
  if (!checked.ok()) return InvalidArgument(Join(field, checked.message()));

  // Calibration reference.
  s.calibration_id = config.calibration_id();
  s.calibration_version = config.calibration_version();
  if (!s.calibration_id.empty()) {
    TOF_RETURN_IF_ERROR(
        ValidateCalibrationId(s.calibration_id, Join(field, "calibration_id")));
  } else if (s.needs_calibration()) {
    for (Refinement r : p.refinements) {
      if (RefinementNeedsCalibration(r)) {
        return Field(
            Join(field, "calibration_id"),
            "required by refinement " + std::string(RefinementName(r)));
      }
    }
  }
  if (s.calibration_id.empty() && s.calibration_version != 0) {
    return Field(Join(field, "calibration_version"),
                 std::to_string(s.calibration_version) +
                     " given without a calibration_id");
  }
  s.max_in_flight = config.max_in_flight();
  return s;
}

v1::StreamConfig StreamSettingsToProto(const StreamSettings& s) {
  v1::StreamConfig c;
  const PipelineConfig& p = s.pipeline;
  v1::SensorGeometry* sensor = c.mutable_sensor();
  sensor->set_rows(static_cast<std::uint32_t>(s.geometry.rows));
  sensor->set_cols(static_cast<std::uint32_t>(s.geometry.cols));
  sensor->set_layout(SampleLayoutToProto(s.geometry.layout));
  sensor->set_sensor_id(s.geometry.sensor_id);
  MosaicTileToProto(p.tile, sensor->mutable_tile());
  FrequencyPlanToProto(p.plan, c.mutable_frequency_plan());
  c.set_method(MethodToProto(p.method));
  c.set_max_paths(static_cast<std::uint32_t>(p.max_paths));
  c.set_idft_lambda(p.idft.lambda);
  c.set_min_separation_m(p.idft.min_separation_m);
  for (Refinement r : p.refinements) c.add_refinements(RefinementToProto(r));
  c.set_cadzow_iterations(static_cast<std::uint32_t>(p.cadzow_iterations));
  c.set_calibration_id(s.calibration_id);
  c.set_calibration_version(s.calibration_version);
  c.set_estimate_path_count(p.matrix_pencil.estimate_path_count);
  c.set_path_count_threshold(p.matrix_pencil.path_count_threshold);
  c.set_max_in_flight(s.max_in_flight);
  if (std::find(p.refinements.begin(),
                p.refinements.end(),
                Refinement::kPolish) != p.refinements.end()) {
    PolishOptionsToProto(p.polish, c.mutable_polish());
  }
  return c;
}

}  // namespace tof::wire
