#pragma once
// The reconstruction half of a stream's configuration as the CLIs spell it
// (--method, --max-paths, --refine irf,sc,..., --polish-*), turned into a
// validated tof.v1.StreamConfig for a given simulated sensor.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tof/pipeline.h"
#include "tof/sim/sensor_config.h"
#include "tof/status.h"
#include "tof/v1/reconstruction.pb.h"

namespace tof::client {

struct ReconstructionOptions {
  std::string method = "matrix-pencil";  // baseline | idft | matrix-pencil
  int max_paths = 2;
  std::string
      refine;  // comma list of irf, sc, pdf-sc, cadzow, polish; "" = none
  std::string calibration_id;             // needed by irf, sc, pdf-sc
  std::uint32_t calibration_version = 0;  // 0 = latest
  bool estimate_path_count = true;        // matrix pencil per-pixel count
  double path_count_threshold = 0;        // 0 = library default
  double idft_lambda = 0;                 // 0 = 1000
  double min_separation_m = 0;            // 0 = 1 m
  int cadzow_iterations = 0;              // 0 = 15
  std::uint32_t max_in_flight = 0;        // 0 = server default
  // Polishing (polish in `refine`); unset = the library default, and the
  // StreamConfig's polish field stays absent.
  std::optional<std::uint32_t> polish_iterations;  // [1, 100]; 6
  std::optional<double> polish_tolerance_m;        // >= 0; 1e-7 m
  std::optional<std::uint32_t> polish_restarts;    // [0, 8]; 1
  std::optional<double> polish_restart_coherence;  // [0, 1); 0.5
  std::optional<double> polish_tolerance_sigma;    // >= 0; 0.01
};

// "irf,sc" -> {kIrf, kSelfCompensation}. Empty string -> none. Errors name
// the unknown entry or a repeated one ("--refine: 'sc' appears twice").
StatusOr<std::vector<Refinement>> ParseRefinementList(std::string_view list);

// Builds the StreamConfig for frames of `sensor` (geometry, plan, tile,
// layout) and validates it exactly as the server will
// (wire::StreamSettingsFromProto), so flag mistakes are reported before any
// connection is made. Errors name the flag.
StatusOr<tof::v1::StreamConfig> MakeStreamConfig(
    const ReconstructionOptions& options,
    const sim::SensorConfig& sensor,
    const std::string& sensor_id);

}  // namespace tof::client
