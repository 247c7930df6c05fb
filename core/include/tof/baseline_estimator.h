#pragma once
// Baseline four-bucket method (paper eq. 2): the phase of the base-frequency
// coefficient alone, one path, depth = c phi / (4 pi f).

#include "tof/estimator.h"

namespace tof {

// Uses the lowest harmonic of `plan` (l = 1 by default). Always one path.
StatusOr<std::unique_ptr<Estimator>> MakeBaselineEstimator(
    const FrequencyPlan& plan);

}  // namespace tof
