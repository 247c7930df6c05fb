#include "tof/accuracy/method_chain.h"

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "tof/make_estimator.h"
#include "tof/mosaic_tile.h"
#include "tof/pipeline.h"

namespace tof::accuracy {
namespace {

// The first `count` pixels of `cube`, as a 1 x count cube.
PhasorCube FirstPixels(const PhasorCube& cube, int count) {
  PhasorCube out;
  out.rows = 1;
  out.cols = count;
  out.data = cube.data.leftCols(count);
  return out;
}

}  // namespace

StatusOr<MethodRun> RunMethod(const MethodSpec& spec,
                              const FrequencyPlan& plan,
                              const CalibrationData& calibration,
                              const PhasorCube& input,
                              int max_paths) {
  if (input.frequency_count() != plan.size()) {
    return InvalidArgument("method '" + spec.label + "': cube has " +
                           std::to_string(input.frequency_count()) +
                           " frequencies, plan " + std::to_string(plan.size()));
  }
  if (spec.batched && spec.method != Method::kMatrixPencil) {
    return InvalidArgument("method '" + spec.label +
                           "': only the matrix pencil has batch kernels");
  }
  PipelineConfig config;
  config.plan = plan;
  // The cube is decoded already; a 1 x N tile of the plan satisfies the
  // pipeline's tile check for any plan.
  StatusOr<MosaicTile> tile = MosaicTile::ForPlan(plan, 1, plan.size());
  if (!tile.ok()) return tile.status();
  config.tile = *tile;
  config.method = spec.method;
  config.idft.lambda = spec.idft_lambda;
  config.batch_kernels = spec.batched;
  config.refinements = spec.refinements;
  if (spec.polish) config.refinements.push_back(Refinement::kPolish);
  EstimatorOptions estimator_options;
  estimator_options.idft = config.idft;
  StatusOr<int> supported =
      MaxSupportedPaths(spec.method, plan, estimator_options);
  if (!supported.ok()) return supported.status();
  config.max_paths = std::min(max_paths, *supported);
  // The pipeline checks that the calibration has what the refinements use.
  StatusOr<std::unique_ptr<Pipeline>> pipeline = Pipeline::Create(
      std::move(config), std::make_shared<const CalibrationData>(calibration));
  if (!pipeline.ok()) {
    return InvalidArgument("method '" + spec.label +
                           "': " + pipeline.status().message());
  }

  if (spec.batched && input.pixel_count() > 0) {
    // One untimed run first: a batch call's first run in a process pays
    // one-time costs (kernel selection, first touch of its buffers).
    std::vector<PixelPaths> scratch;
    TOF_RETURN_IF_ERROR((*pipeline)->RunOnCube(
        FirstPixels(input, std::min(input.pixel_count(), 8)),
        nullptr,
        &scratch));
  }
  // Single-threaded (no pool), for reproducible timings.
  MethodRun run;
  StageTimings timings;
  TOF_RETURN_IF_ERROR(
      (*pipeline)->RunOnCube(input, nullptr, &run.paths, &timings));
  run.refine_s = timings.refine_s;
  run.estimate_s = timings.estimate_s - timings.polish_s;
  run.polish_s = timings.polish_s;
  return run;
}

CalibrationData FirstFrequencies(const CalibrationData& calibration,
                                 int count) {
  CalibrationData out;
  out.id = calibration.id;
  out.version = calibration.version;
  out.plan = *FrequencyPlan::FirstHarmonics(
      count, calibration.plan.base_frequency_hz());
  if (calibration.irf_gains.size() >= count) {
    out.irf_gains = calibration.irf_gains.head(count);
  }
  return out;
}

PhasorCube FirstFrequencies(const PhasorCube& cube, int count) {
  PhasorCube out;
  out.rows = cube.rows;
  out.cols = cube.cols;
  out.data = cube.data.topRows(count);
  return out;
}

}  // namespace tof::accuracy
