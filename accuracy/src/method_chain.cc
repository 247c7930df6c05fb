#include "tof/accuracy/method_chain.h"

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "tof/baseline_estimator.h"
#include "tof/cadzow.h"
#include "tof/fast_matrix_pencil.h"
#include "tof/fast_polish.h"
#include "tof/idft_estimator.h"
#include "tof/irf_calibration.h"
#include "tof/matrix_pencil.h"
#include "tof/path_polish.h"
#include "tof/self_compensation.h"

namespace tof::accuracy {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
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
  StatusOr<std::unique_ptr<Estimator>> estimator =
      InvalidArgument("unknown method");
  switch (spec.method) {
    case Method::kBaseline:
      estimator = MakeBaselineEstimator(plan);
      break;
    case Method::kIdft: {
      IdftOptions options;
      options.lambda = spec.idft_lambda;
      estimator = MakeIdftEstimator(plan, options);
      break;
    }
    case Method::kMatrixPencil:
      if (spec.batched) {
        auto fast = MakeFastMatrixPencilEstimator(plan);
        if (!fast.ok()) return fast.status();
        estimator = std::unique_ptr<Estimator>(std::move(*fast));
      } else {
        estimator = MakeMatrixPencilEstimator(plan);
      }
      break;
  }
  if (!estimator.ok()) return estimator.status();
  const int paths = std::min(max_paths, (*estimator)->max_supported_paths());
  // The batch interface of the estimator made above (batched specs only).
  const auto* batch_estimator =
      spec.batched
          ? static_cast<const FastMatrixPencilEstimator*>(estimator->get())
          : nullptr;

  MethodRun run;
  PhasorCube cube = input;
  auto start = Clock::now();
  for (Refinement r : spec.refinements) {
    switch (r) {
      case Refinement::kIrf:
        TOF_RETURN_IF_ERROR(ApplyIrfGains(calibration.irf_gains, &cube));
        break;
      case Refinement::kSelfCompensation:
        TOF_RETURN_IF_ERROR(ApplyCompensation(calibration.compensation, &cube));
        break;
      case Refinement::kPdfSelfCompensation:
        TOF_RETURN_IF_ERROR(
            ApplyCompensation(calibration.pdf_compensation, &cube));
        break;
      case Refinement::kCadzow: {
        const CadzowOptions options{15, paths};
        TOF_RETURN_IF_ERROR(ValidateCadzow(plan, options));
        for (int i = 0; i < cube.pixel_count(); ++i) {
          CadzowDenoise(options, cube.data.col(i));
        }
        break;
      }
      default:
        return InvalidArgument("method '" + spec.label +
                               "': refinement '" +
                               std::string(RefinementName(r)) +
                               "' is not a cube refinement");
    }
  }
  run.refine_s = Since(start);

  run.paths.resize(cube.pixel_count());
  if (spec.batched && cube.pixel_count() > 0) {
    // One untimed batch first: a batch call's first run in a process pays
    // one-time costs (kernel selection, first touch of its buffers) that
    // are as large as a few hundred pixels' work.
    const int warm = std::min(cube.pixel_count(), 8);
    std::vector<PixelPaths> scratch(warm);
    TOF_RETURN_IF_ERROR(
        batch_estimator->EstimateBatch(cube.data.leftCols(warm), paths, scratch));
    if (spec.polish) {
      TOF_RETURN_IF_ERROR(PolishBatch(plan, cube.data.leftCols(warm),
                                      PolishOptions{}, scratch));
    }
  }
  start = Clock::now();
  if (spec.batched) {
    TOF_RETURN_IF_ERROR(batch_estimator->EstimateBatch(cube.data, paths, run.paths));
  } else {
    for (int i = 0; i < cube.pixel_count(); ++i) {
      TOF_RETURN_IF_ERROR(
          (*estimator)->Estimate(cube.data.col(i), paths, &run.paths[i]));
    }
  }
  run.estimate_s = Since(start);
  if (spec.polish) {
    start = Clock::now();
    if (spec.batched) {
      TOF_RETURN_IF_ERROR(
          PolishBatch(plan, cube.data, PolishOptions{}, run.paths));
    } else {
      for (int i = 0; i < cube.pixel_count(); ++i) {
        TOF_RETURN_IF_ERROR(PolishPaths(plan, cube.data.col(i), PolishOptions{},
                                        &run.paths[i]));
      }
    }
    run.polish_s = Since(start);
  }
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
