#pragma once
// A depth-retrieval configuration under test: refinements on the cube, an
// estimator, and optionally the polishing stage, run through the service's
// own Pipeline (pipeline.h) with each stage timed.

#include <string>
#include <vector>

#include "tof/calibration.h"
#include "tof/estimator.h"
#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/pipeline.h"
#include "tof/pixel_paths.h"
#include "tof/status.h"

namespace tof::accuracy {

struct MethodSpec {
  std::string label;  // as shown in tables, e.g. "MP SC+Cadzow"
  Method method = Method::kMatrixPencil;
  std::vector<Refinement> refinements;  // kIrf, kSelfCompensation, ...
  bool polish = false;                  // PolishPaths after estimation
  double idft_lambda = 1000.0;
  // Matrix pencil only: the service's batch kernels on the whole cube
  // (FastMatrixPencilEstimator::EstimateBatch, then PolishBatch) instead of
  // the reference's per-pixel Estimate and PolishPaths. The same answers
  // within the kernels' tolerances; the timings are what differ.
  bool batched = false;
};

struct MethodRun {
  std::vector<PixelPaths> paths;  // one per pixel of the cube
  double refine_s = 0.0;          // wall time of the refinements
  double estimate_s = 0.0;        // estimator
  double polish_s = 0.0;          // polishing
};

// Runs `spec` on `cube` for up to max_paths paths per pixel (fewer when the
// method supports fewer), single-threaded (for reproducible timings).
// `calibration` must hold the fields the refinements use, made for `plan`
// (the cube's plan); errors name the spec's label and the pipeline's rule.
StatusOr<MethodRun> RunMethod(const MethodSpec& spec,
                              const FrequencyPlan& plan,
                              const CalibrationData& calibration,
                              const PhasorCube& cube,
                              int max_paths);

// The calibration restricted to the first `count` frequencies of `plan`
// (IRF gains only; compensation matrices are dropped).
CalibrationData FirstFrequencies(const CalibrationData& calibration, int count);
// The first `count` rows of a cube.
PhasorCube FirstFrequencies(const PhasorCube& cube, int count);

}  // namespace tof::accuracy
