#pragma once
// Nonlinear least-squares polishing of an estimator's paths: the maximum
// likelihood fit of the model of crlb.h,
//
//   minimise_{t, a}  sum_l | X_l - sum_k a_k exp(-j w_l t_k) |^2,
//
// started from the depths another estimator (normally the matrix pencil)
// found. Under white Gaussian noise this is the ML estimate, whose error
// reaches the Cramer-Rao bound of crlb.h above the threshold SNR.
//
// Method: variable projection (Golub & Pereyra 1973). For fixed delays the
// amplitudes solve a linear least-squares problem on the stacked real system
// [Re V; Im V] a = [Re X; Im X] (real a_k) or its complex counterpart; the
// projected residual is minimised over the delays alone by Levenberg-Marquardt
// with Kaufman's Jacobian J and Newton's Hessian: J^T J plus the residual's
// curvature along each path's own depth, so that the descent converges
// quadratically even where the residual is large (an unmodelled weak path,
// what SC leaves of the distortion), where J^T J alone converges only
// linearly; J^T J where that sum is not positive definite. Followed by
// residual restarts (see PolishOptions). Fixed-size Eigen kernels for P <= 3.
//
// With real amplitudes the answer must have a_k >= 0 (reflectivities): a
// descent or restart ending with a negative amplitude is not accepted.
//
// Contract: the polished paths replace `inout` only if the fit's cost is
// lower than the cost of the same amplitude model at the starting depths;
// otherwise `inout` is left exactly as it was (the estimator's answer).
// Replaced paths: depths wrapped into [0, plan.unambiguous_range_m()) and
// re-sorted by depth, amplitude[k] = |a_k|, residual = ||X - V a|| / ||X||.

#include "tof/crlb.h"
#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/pixel_paths.h"
#include "tof/status.h"

namespace tof {

// Residual restarts search the residual's periodogram on a grid of this
// many points per frequency per unambiguous range (4x oversampled), then
// descend from its peak.
inline constexpr int kPolishRestartGridPerFrequency = 4;

// A restart's descent is abandoned when, after kPolishRestartProbeSteps[i]
// accepted Levenberg-Marquardt steps, its cost is still above
// kPolishRestartAbandonRatio[i] times the cost of the fit the restart tries
// to improve: it is settling into a basin worse than the current one.
// The bounds are loose for the restarts that matter: on every restart
// descent of `tof-accuracy efficiency`, `snr` and `multipath`, each one that
// lowered the cost by more than 1 % stayed below both, while most of the
// others exceed one of them and are cut short (docs/performance-log.md has
// the counts).
inline constexpr int kPolishRestartProbes = 2;
inline constexpr int kPolishRestartProbeSteps[kPolishRestartProbes] = {2, 3};
inline constexpr double kPolishRestartAbandonRatio[kPolishRestartProbes] = {
    100.0, 5.0};

struct PolishOptions {
  // Real amplitudes once the IRF is calibrated (the physical model); use
  // kComplex on uncalibrated data, where each path keeps a free phase.
  AmplitudeModel amplitude_model = AmplitudeModel::kReal;
  // Levenberg-Marquardt iterations (accepted steps; each solves a P x P
  // system).
  int max_iterations = 6;
  // Stop when a proposed step moves every depth by less than this, metres
  // (the step is taken if it lowers the cost; rejected, it means the
  // gradient is at the cost's rounding level).
  double depth_tolerance_m = 1e-7;
  // Also stop when every depth's proposed step is below this share of that
  // depth's standard error as the fit itself estimates it:
  //   |step_q| <= depth_tolerance_sigma * sigma_q,
  //   sigma_q^2 = (cost / (2N - 2P)) / (J^T J)_qq   (2N - 3P with complex
  //   amplitudes: the real degrees of freedom left),
  // the noise variance per real component estimated from the residual over
  // the Fisher information of d_q (J the Jacobian of the residual with the
  // amplitudes projected out, so 1 / (J^T J)_qq is a lower bound on the
  // Cramer-Rao variance's diagonal). Iterating on would move a depth by
  // less than this share of its own uncertainty: at the default 0.01 the
  // added error variance is at most 1e-4 of the estimate's. Where the
  // residual is large (model mismatch, e.g. an unmodelled weak path) the
  // descent converges only linearly and this is what ends it; on noise-free
  // data sigma_q -> 0 and depth_tolerance_m does. 0 = off. Finite, >= 0.
  double depth_tolerance_sigma = 0.01;
  // Initial LM damping relative to the mean diagonal of J^T J.
  double initial_damping = 1e-3;
  // Rounds of residual restarts after the first descent: each round moves
  // each path in turn to the strongest peak of the residual's periodogram
  // and descends again, keeping the lowest cost (recovers a weak path the
  // estimator put in the wrong basin). 0 = plain local descent.
  int residual_restarts = 1;
  // Coherence gate of the restarts: a restart round runs only when the
  // strongest peak of the residual's periodogram, max over the restart grid
  // of |sum_l r_l exp(+j w_l t)|^2, exceeds restart_coherence * N * ||r||^2
  // (r = X - V a at the current best depths); otherwise the restarts stop
  // and the current fit is the answer. Peak / (N ||r||^2) is the share of
  // the residual's energy one path at the peak would explain: at most 1
  // (Cauchy-Schwarz), near 1 when a path the estimator missed or misplaced
  // dominates the residual, about ln(4N) / N for white noise (E|sum_l r_l
  // exp(+j w_l t)|^2 = ||r||^2 at every t). The default 0.5 is 8 ||r||^2 at
  // N = 16, which white noise alone exceeds at one of the 64 grid points
  // with probability about 2 %; on shorter plans the same share keeps the
  // gate able to open (a fixed multiple of ||r||^2 >= N never could).
  // 0 = always restart (every round runs). Finite, in [0, 1).
  double restart_coherence = 0.5;
};

// Errors: invalid options (iterations < 1; negative restarts; tolerance or
// damping negative or not finite; restart coherence outside [0, 1)), x's size
// differs from the plan or holds NaN/Inf, inout is null or its count is outside
// 1..kMaxPaths or above what the plan identifies (P with real amplitudes
// needs 2P <= 2N, complex 3P <= 2N), or a starting depth is not finite. A pixel
// with count == 0 is left alone (OK).
Status PolishPaths(const FrequencyPlan& plan,
                   const Eigen::Ref<const PhasorVector>& x,
                   const PolishOptions& options,
                   PixelPaths* inout);

// Checks the options alone (for configuration-time validation).
Status ValidatePolishOptions(const PolishOptions& options);

}  // namespace tof
