#pragma once
// Internal helpers shared by the estimators (not part of the public API).

#include <string_view>

#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/pixel_paths.h"
#include "tof/status.h"

namespace tof::internal {

// Checks the common Estimate() preconditions; the message starts with the
// estimator's name.
Status CheckEstimateInput(std::string_view estimator,
                          const Eigen::Ref<const PhasorVector>& x,
                          int expected_size,
                          int max_paths,
                          int max_supported_paths);

// Matrix pencil parameter L for P paths and N samples: N / 2 unless
// `requested` > 0, clamped so that L >= P and 2 (N - L) >= P (the stacked
// forward-backward Hankel has 2 (N - L) rows and L + 1 columns).
int ChoosePencilParameter(int requested, int n, int p);

// Wraps a delay into [0, period).
double WrapDelay(double delay_s, double period_s);

// Complex least-squares amplitudes a = argmin ||x - V a||, V(l, k) =
// exp(-j w_l t_k), for the first paths->count depths. Writes |a_k| into
// paths->amplitude when `set_amplitudes`, and always the relative residual.
void FitAmplitudes(const FrequencyPlan& plan,
                   const Eigen::Ref<const PhasorVector>& x,
                   bool set_amplitudes,
                   PixelPaths* paths);

}  // namespace tof::internal
