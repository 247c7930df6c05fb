#pragma once
// Cadzow denoising exactly as the paper's Algorithm 1: alternate projections
// of the Toeplitz matrix of X_{-L..L} onto rank P (truncated SVD) and back
// onto Toeplitz structure (diagonal averaging), a fixed number of times.
//
// The sensor measures X_1..X_L (L = N); X_{-l} = conj(X_l) because the scene
// response is real, so T is (L+1) x (L+1) Hermitian Toeplitz. The DC term X_0
// is cancelled by the differential four-bucket read-out, so it is treated as
// a missing sample: initialised to max_l |X_l| and re-estimated by each
// iteration's diagonal averaging (rank-constrained imputation); the measured
// X_1..X_L are replaced by their denoised values. The plan must be l = s..sL
// with step s (uniform and starting at s), so that X_0 is the one gap.

#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/status.h"

namespace tof {

struct CadzowOptions {
  int iterations = 15;  // Algorithm 1 uses 15
  int rank = 1;         // P, the number of paths kept
};

// Plan requirement above; Errors: rank < 1 or > N, iterations < 1.
Status ValidateCadzow(const FrequencyPlan& plan, const CadzowOptions& options);

// Denoises one pixel's coefficients in place (x has N entries, plan order).
// The rank-P projection of each iteration is computed by a few orthogonal
// iterations warm-started from the previous iteration's eigenvectors, not a
// full eigendecomposition; the result equals CadzowDenoiseReference's to
// ~1e-9 relative (tests/core/cadzow_test.cc).
void CadzowDenoise(const CadzowOptions& options, Eigen::Ref<PhasorVector> x);

// The straightforward Algorithm 1 (full eigendecomposition of T in every
// iteration), kept as the reference the tests compare CadzowDenoise with.
void CadzowDenoiseReference(const CadzowOptions& options,
                            Eigen::Ref<PhasorVector> x);

}  // namespace tof
