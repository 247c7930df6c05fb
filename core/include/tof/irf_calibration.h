#pragma once
// IRF calibration (paper sec. III-A, last paragraph): the instrument response
// scales and phase-shifts each frequency's coefficient, X_l = g_l X_l^ideal.
// Element-wise division by the measured response g_l is the frequency-domain
// equivalent of deconvolving the IRF in time.

#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/status.h"

namespace tof {

// Smallest |g_l| accepted; a smaller gain means the frequency is not measured.
inline constexpr double kMinIrfGainMagnitude = 1e-12;

// Measures g_l from the coefficients `x` of one reference target at known
// depth and amplitude: g_l = x_l / (amplitude * exp(-j w_l t_ref)).
// Errors: size mismatch with the plan, non-positive amplitude, depth outside
// [0, range), or a resulting |g_l| below kMinIrfGainMagnitude.
StatusOr<PhasorVector> MeasureIrfGains(const Eigen::Ref<const PhasorVector>& x,
                                       const FrequencyPlan& plan,
                                       double reference_depth_m,
                                       double reference_amplitude);

// Checks gains: one per frequency, finite, |g_l| >= kMinIrfGainMagnitude.
Status ValidateIrfGains(const PhasorVector& gains, int frequency_count);

// X_l <- X_l / g_l for every pixel of the cube. Errors as ValidateIrfGains.
Status ApplyIrfGains(const PhasorVector& gains, PhasorCube* cube);

}  // namespace tof
