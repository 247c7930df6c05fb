#pragma once
// Self-compensation (paper sec. IV-A/B): a linear operator C (N x N) maps the
// distorted coefficients of every pixel to the ideal partial-DFT model,
// X_I ~= C X_l, cancelling systematic errors such as harmonic distortion.
//
//   plain SC       C = Phi_I pinv(Phi_l)                          (eq. 19)
//   PDF-weighted   C = Phi_I W Phi_l^* (Phi_l W Phi_l^*)^-1         (eq. 21)
//
// Phi_l (N x eta) holds the measured (or simulated) coefficients of one unit
// target swept over a grid of eta delays; Phi_I is the ideal partial DFT
// Phi_I(l, k) = exp(-j w_l t_k) on the same grid. W is diagonal with
// W_kk = sqrt(pdf(d_k)) (eq. 20), where entries with pdf < 1e-4 are masked
// to 0 (the mask is applied to the normalised PDF before the square root).

#include <vector>

#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/status.h"

namespace tof {

inline constexpr double kPdfMaskThreshold = 1e-4;
// A Gram matrix Phi W Phi^* with reciprocal condition number below this is
// reported as singular.
inline constexpr double kMinReciprocalCondition = 1e-12;

// Phi_I(l, k) = exp(-j w_l t_k) for the plan's frequencies and delays t_k (s).
PhasorMatrix IdealSensingMatrix(const FrequencyPlan& plan,
                                const std::vector<double>& delays_s);

// Eq. 19. `measured` is N x eta (N = plan size, eta >= N), `delays_s` has eta
// entries. Errors: shape mismatch, non-finite entries, rank-deficient Phi_l.
StatusOr<PhasorMatrix> BuildSelfCompensation(
    const FrequencyPlan& plan,
    const PhasorMatrix& measured,
    const std::vector<double>& delays_s);

// Eq. 20: W_kk = sqrt(p_k) after normalising `pdf` (one value per delay,
// non-negative, not all zero) to unit l1 norm and masking p_k < 1e-4 to 0.
StatusOr<std::vector<double>> PdfWeights(const std::vector<double>& pdf);

// Eq. 21 with W from PdfWeights(pdf). Errors as above, plus a PDF whose
// unmasked support leaves Phi_l W Phi_l^* singular.
StatusOr<PhasorMatrix> BuildPdfSelfCompensation(
    const FrequencyPlan& plan,
    const PhasorMatrix& measured,
    const std::vector<double>& delays_s,
    const std::vector<double>& pdf);

// A compensation matrix's bounds (ValidateCompensation): its largest gain
// (singular value; coefficient units out per unit in) at most
// kMaxCompensationGain, so amplitudes stay representable; for eq. 19's C
// (invertible) also its smallest over largest singular value at least
// kMinCompensationReciprocalCondition. BuildSelfCompensation's matrices
// meet that: its sweep checks bound the squared condition of Phi_l and
// Phi_I by kMinReciprocalCondition.
inline constexpr double kMinCompensationReciprocalCondition = 1e-8;
inline constexpr double kMaxCompensationGain = 1e12;

// Checks C: N x N, finite, not zero, within the gain bound and, with
// `invertible` (plain SC, eq. 19: a singular C maps different scenes onto
// the same coefficients), within the condition bound. Eq. 21's C projects
// onto the depth PDF's support and may be rank-deficient by design.
Status ValidateCompensation(const PhasorMatrix& c,
                            int frequency_count,
                            bool invertible);

// cube.data <- C * cube.data (one matrix product for the whole frame).
Status ApplyCompensation(const PhasorMatrix& c, PhasorCube* cube);

}  // namespace tof
