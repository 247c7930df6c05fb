#pragma once
// The client side of `calib build`: a calibration sweep (simulated with
// sensor-sim, or loaded from .npy files) turned into a
// tof.v1.BuildFromSweepRequest, optionally with IRF gains and a depth PDF
// derived from the same data.

#include <string>
#include <vector>

#include "tof/client/simulated_camera.h"
#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/sim/scene.h"
#include "tof/status.h"
#include "tof/v1/calibration.pb.h"

namespace tof::client {

struct SweepRequestOptions {
  std::string id;           // calibration id (required)
  std::string sensor_id;    // default: simulation.sensor_id
  std::string kind = "sc";  // sc | pdf-sc | both
  bool irf_gains = true;    // also send IRF gains measured from the sweep
  // Load the sweep from this directory (as `tof-sim sweep` writes it)
  // instead of simulating it:
  //   sweep_delays_s.npy  float64 [eta]
  //   sweep_measured.npy  complex128 [N][eta] (plan order, N = 16)
  //   sweep_depth_pdf.npy float64 [eta] (optional; else the PDF comes from
  //                       the simulated scene, see below)
  // The names without the "sweep_" prefix are accepted too. The target
  // amplitude is taken as 1 for the IRF gains.
  std::string sweep_dir;
  // The simulated sensor (sweep source) and scene (depth PDF source).
  SimulationOptions simulation;
  int steps = 201;          // eta, delays over one period of f0
  int frames_per_step = 1;  // frames averaged per delay
  // "key=value" entries stored as calibration metadata.
  std::vector<std::string> metadata;
};

// IRF gains from a sweep by least squares on the fundamental:
//   g_l = (1 / eta) sum_k measured(l, k) exp(+j w_l t_k) / target_amplitude.
// Over a uniform sweep covering whole periods, harmonic distortion (which
// lands on other frequencies) averages out. Errors: shape mismatch,
// non-finite values, amplitude <= 0, a gain below kMinIrfGainMagnitude.
StatusOr<PhasorVector> IrfGainsFromSweep(const FrequencyPlan& plan,
                                         const PhasorMatrix& measured,
                                         const std::vector<double>& delays_s,
                                         double target_amplitude);

// Depth PDF on the sweep's delays: every ground-truth path of every pixel
// (equal weight) is counted at the sweep delay nearest to 2 d / c (modulo
// the sweep's period); the histogram is normalised to unit l1 norm.
// Errors: no delays, no path in the truth, fewer than `min_support`
// non-zero bins (the PDF-weighted Gram matrix would be singular).
StatusOr<std::vector<double>> DepthPdfOnDelays(
    const sim::GroundTruth& truth,
    const std::vector<double>& delays_s,
    double period_s,
    int min_support);

// Assembles the request. Errors name the flag or file that is wrong.
StatusOr<tof::v1::BuildFromSweepRequest> MakeBuildFromSweepRequest(
    const SweepRequestOptions& options);

}  // namespace tof::client
