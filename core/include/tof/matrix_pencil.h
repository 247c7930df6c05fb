#pragma once
// Matrix pencil (Hua & Sarkar 1990, paper ref. [40]) for P paths from N
// uniformly spaced coefficients X_l = sum_k a_k z_k^l, z_k = exp(-j s w0 t_k).
//
// Forward-backward form: because |z_k| = 1 (real scene response), the
// conjugated, reversed sequence conj(X_{N+1-l}) is a sum of the same
// exponentials, so the backward Hankel matrix is stacked under the forward
// one. This is how the conjugate symmetry X_{-l} = conj(X_l) of a real
// response enters without needing the DC coefficient X_0 (which the
// differential read-out cancels). The pencil parameter L (window) defaults
// to N / 2 (MatrixPencilOptions::pencil_parameter).
// Steps: SVD of the stacked Hankel -> rank-P right subspace -> eigenvalues
// of the shift-invariance pencil -> depths; amplitudes by least squares on
// the Vandermonde matrix of the plan's actual harmonics.

#include <vector>

#include "tof/estimator.h"

namespace tof {

struct MatrixPencilOptions {
  // Pencil parameter L: Hankel has N - L rows (x2 stacked) and L + 1
  // columns. 0 = automatic: floor(N / 2) (8 for N = 16). The value used,
  // given or automatic, is clamped to [P, N - ceil(P / 2)] (to the upper
  // end when that is below P), so that L >= P and 2 (N - L) >= P.
  int pencil_parameter = 0;
  // Estimate the path count per pixel instead of always returning max_paths
  // (see path_count.h for the rule).
  bool estimate_path_count = false;
  double path_count_threshold = 0.05;
};

// The plan must be uniform (arithmetic progression of harmonics) with N >= 2.
// max_supported_paths() is the largest P for which the stacked Hankel still
// has rank headroom: P <= floor(2N/3) (10 for N = 16).
StatusOr<std::unique_ptr<Estimator>> MakeMatrixPencilEstimator(
    const FrequencyPlan& plan, const MatrixPencilOptions& options = {});

// The singular values (descending) of the forward-backward Hankel matrix of
// x with pencil parameter L; the path-count rule works on these.
std::vector<double> ForwardBackwardHankelSingularValues(
    const Eigen::Ref<const PhasorVector>& x, int pencil_parameter);

}  // namespace tof
