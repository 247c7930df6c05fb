#pragma once
// tof.v1.StreamConfig <-> core configuration (tof::PipelineConfig plus the
// frame geometry and the stream's calibration reference).
//
// Validation (StreamSettingsFromProto) rejects every bad field with
// INVALID_ARGUMENT and a message that starts with the field path, e.g.
//   "config.max_paths: 0 is not in [1, 10]".
// Defaults applied to proto3 zero values:
//   frequency_plan absent            -> 4 MHz, l = 1..16
//   frequency_plan.base_frequency_hz 0 -> 4 MHz; harmonics empty -> 1..16
//   sensor.tile absent               -> the plan row-major in a square tile
//                                       (4x4 for 16 harmonics); an error if
//                                       N is not a perfect square
//   idft_lambda 0 -> 1000, min_separation_m 0 -> 1 m, cadzow_iterations
//   0 -> 15, path_count_threshold 0 -> kDefaultPathCountThreshold,
//   calibration_version 0 -> latest, max_in_flight 0 -> server default.
// polish (PolishSettings, proto3 optional fields): each absent field keeps
// the tof::PolishOptions default (max_iterations 6, depth_tolerance_m 1e-7,
// depth_tolerance_sigma 0.01, residual_restarts 1, restart_coherence 0.5);
// a present one is checked against the caps below and
// tof::ValidatePolishOptions. Any field present while refinements do not
// include polish is an error ("config.polish: ..."),
// not silently ignored; an empty PolishSettings is the same as absent.
// Required (no default): sensor.rows, sensor.cols, sensor.layout, method,
// max_paths; calibration_id when a refinement needs calibration data
// (irf, sc, pdf-sc).

#include <cstdint>
#include <string>
#include <string_view>

#include "tof/frequency_plan.h"
#include "tof/mosaic_tile.h"
#include "tof/pipeline.h"
#include "tof/raw_frame.h"
#include "tof/status.h"
#include "tof/v1/reconstruction.pb.h"
#include "tof/v1/sensor.pb.h"

namespace tof::wire {

// Limits that keep a hostile configuration from exhausting the server.
inline constexpr int kMaxSensorDimension = 16384;  // subpixels per side
inline constexpr int kMaxTileDimension = 64;
inline constexpr int kMaxHarmonicCount = 256;
inline constexpr int kMaxHarmonicIndex = 65536;
inline constexpr double kMaxIdftLambda = 10000.0;
inline constexpr int kMaxCadzowIterations = 1000;
inline constexpr double kDefaultIdftLambda = 1000.0;
inline constexpr double kDefaultMinSeparationM = 1.0;
// A base modulation frequency outside this range is refused: below 1 kHz the
// unambiguous range (c / 2 f0) exceeds 150 km and depths lose float32
// resolution; above 10 GHz it is under 1.5 cm. (iToF sensors modulate at
// 1-500 MHz; the sensor here at 4 MHz.)
inline constexpr double kMinBaseFrequencyHz = 1e3;
inline constexpr double kMaxBaseFrequencyHz = 1e10;
inline constexpr int kDefaultCadzowIterations = 15;
// Polishing: iterations per descent, and restart rounds (each round costs
// about one more descent per path).
inline constexpr int kMaxPolishIterations = 100;
inline constexpr int kMaxPolishRestarts = 8;

// The sensor's raw frame geometry, in subpixels.
struct FrameGeometry {
  int rows = 0;
  int cols = 0;
  SampleLayout layout = SampleLayout::kFourTap;
  std::string sensor_id;

  // Samples one frame carries: rows * cols * SamplesPerSubpixel(layout).
  std::size_t sample_count() const {
    return static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols) *
           static_cast<std::size_t>(SamplesPerSubpixel(layout));
  }
};

// Everything a StreamConfig says, in core types.
struct StreamSettings {
  PipelineConfig pipeline;
  FrameGeometry geometry;
  std::string calibration_id;             // "" = none
  std::uint32_t calibration_version = 0;  // 0 = latest at stream start
  std::uint32_t max_in_flight = 0;        // 0 = server default

  int macro_rows() const { return geometry.rows / pipeline.tile.height(); }
  int macro_cols() const { return geometry.cols / pipeline.tile.width(); }
  // True when a refinement reads calibration data (irf, sc, pdf-sc).
  bool needs_calibration() const;
};

// Plan from the wire with the defaults above; errors name `field`.
StatusOr<FrequencyPlan> FrequencyPlanFromProto(const v1::FrequencyPlan& plan,
                                               std::string_view field);
void FrequencyPlanToProto(const FrequencyPlan& plan, v1::FrequencyPlan* out);

// Tile from the wire (absent -> square default for `plan`), validated
// against `plan`; errors name `field`.
StatusOr<MosaicTile> MosaicTileFromProto(const v1::MosaicTile& tile,
                                         const FrequencyPlan& plan,
                                         std::string_view field);
void MosaicTileToProto(const MosaicTile& tile, v1::MosaicTile* out);

// Validates `config` completely (field paths start with `field`, "config"
// by default) and converts it.
StatusOr<StreamSettings> StreamSettingsFromProto(
    const v1::StreamConfig& config, std::string_view field = "config");

// The inverse: every field written explicitly (no zero defaults), so the
// result round-trips through StreamSettingsFromProto. `polish` is written
// (all five fields) only when the refinements include polish;
// PolishOptions::amplitude_model and initial_damping are not on the wire
// and come back as the library defaults.
v1::StreamConfig StreamSettingsToProto(const StreamSettings& settings);

}  // namespace tof::wire
