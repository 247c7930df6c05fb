#pragma once
// The one place a Method becomes an estimator (the pipeline, the accuracy
// harness and the wire's checks all ask here).

#include <memory>

#include "tof/estimator.h"
#include "tof/fast_matrix_pencil.h"
#include "tof/frequency_plan.h"
#include "tof/idft_estimator.h"
#include "tof/matrix_pencil.h"
#include "tof/status.h"

namespace tof {

struct EstimatorOptions {
  IdftOptions idft;                   // Method::kIdft
  MatrixPencilOptions matrix_pencil;  // Method::kMatrixPencil
  // Matrix pencil: the batch kernels (fast_matrix_pencil.h, what the
  // service runs) when true, else the per-pixel reference (matrix_pencil.h)
  // they are tested against. The same estimates within the kernels'
  // tolerances.
  bool batch_kernels = true;
};

// An estimator, and its batch interface when it has one.
struct MethodEstimator {
  std::unique_ptr<Estimator> estimator;
  // The same object as `estimator` through its batch interface (the matrix
  // pencil with batch_kernels), else null: run it per pixel.
  const FastMatrixPencilEstimator* batch = nullptr;
};

// Errors: those of the method's Make*Estimator (a plan it cannot run on,
// bad options).
StatusOr<MethodEstimator> MakeEstimator(Method method,
                                        const FrequencyPlan& plan,
                                        const EstimatorOptions& options);

// max_supported_paths() of the estimator MakeEstimator would build, without
// building the IDFT's search grid. Errors as MakeEstimator.
StatusOr<int> MaxSupportedPaths(Method method,
                                const FrequencyPlan& plan,
                                const EstimatorOptions& options);

}  // namespace tof
