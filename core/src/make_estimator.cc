#include "tof/make_estimator.h"

#include "tof/baseline_estimator.h"

namespace tof {

StatusOr<MethodEstimator> MakeEstimator(Method method,
                                        const FrequencyPlan& plan,
                                        const EstimatorOptions& options) {
  MethodEstimator out;
  switch (method) {
    case Method::kBaseline: {
      auto made = MakeBaselineEstimator(plan);
      if (!made.ok()) return made.status();
      out.estimator = std::move(*made);
      return out;
    }
    case Method::kIdft: {
      auto made = MakeIdftEstimator(plan, options.idft);
      if (!made.ok()) return made.status();
      out.estimator = std::move(*made);
      return out;
    }
    case Method::kMatrixPencil: {
      if (!options.batch_kernels) {
        auto made = MakeMatrixPencilEstimator(plan, options.matrix_pencil);
        if (!made.ok()) return made.status();
        out.estimator = std::move(*made);
        return out;
      }
      auto made = MakeFastMatrixPencilEstimator(plan, options.matrix_pencil);
      if (!made.ok()) return made.status();
      out.batch = made->get();
      out.estimator = std::move(*made);
      return out;
    }
  }
  return InvalidArgument("unknown method");
}

StatusOr<int> MaxSupportedPaths(Method method,
                                const FrequencyPlan& plan,
                                const EstimatorOptions& options) {
  EstimatorOptions cheap = options;
  // The path limit does not depend on the IDFT's grid; a coarse one keeps
  // this cheap. The reference pencil has the same limit as the batch one.
  cheap.idft.lambda = 1.0;
  cheap.batch_kernels = false;
  StatusOr<MethodEstimator> made = MakeEstimator(method, plan, cheap);
  if (!made.ok()) return made.status();
  return made->estimator->max_supported_paths();
}

}  // namespace tof
