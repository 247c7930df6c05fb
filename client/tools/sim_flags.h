#pragma once
// CLI11 flags for the simulated camera, the reconstruction settings and the
// calibration sweep, shared by tof-client and tof-loadgen.

#include <CLI/CLI.hpp>

#include "tof/client/calibration_sweep.h"
#include "tof/client/simulated_camera.h"
#include "tof/client/stream_options.h"

namespace tof::client::cli {

// --scene --rows --cols --correlation --pulse-width-s --noise --snr-db
// --seed --layout --sensor-id
void AddSimulationFlags(CLI::App* app, SimulationOptions* options);

// --method --max-paths --refine --calibration-id --calibration-version
// --estimate-path-count/--fixed-path-count --path-count-threshold
// --idft-lambda --min-separation-m --cadzow-iterations --polish-iterations
// --polish-tolerance-m --polish-restarts --polish-restart-coherence
// --max-in-flight
void AddReconstructionFlags(CLI::App* app, ReconstructionOptions* options);

// --id --kind --no-irf --sweep-dir --steps --frames-per-step --meta plus the
// simulation flags (the sensor that is swept and the scene for the PDF).
void AddSweepOptions(CLI::App* app, SweepRequestOptions* options);

}  // namespace tof::client::cli
