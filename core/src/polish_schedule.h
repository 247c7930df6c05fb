#pragma once
// Internal: the Levenberg-Marquardt schedule and the separability bound that
// the reference polisher (path_polish.cc) and the batch kernel
// (fast_polish_kernel.inc) share, so both take the same steps.

namespace tof::internal {

// A Gram matrix A^T A with reciprocal condition below this means the paths'
// columns are (numerically) dependent: the depths are not separable.
inline constexpr double kMinGramReciprocalCondition = 1e-12;
// Damping grows by this factor after a rejected step and shrinks after an
// accepted one.
inline constexpr double kDampingFactor = 10.0;
// A step is given up once the damping passes this times (1 + trace(J^T J)).
inline constexpr double kMaxDamping = 1e12;
// The damping a rejected step grows from when it was 0 (pure Gauss-Newton).
inline constexpr double kDampingFloor = 1e-12;

}  // namespace tof::internal
