#pragma once
// Cramer-Rao lower bound on the path depths of the multipath model
//
//   X_l = mu_l(theta) + n_l,   mu_l(theta) = sum_k a_k exp(-j w_l t_k),
//   t_k = 2 d_k / c,  w_l = 2 pi f_l (the plan's frequencies),
//
// with n_l independent circular complex white Gaussian noise of variance
// sigma^2 = E|n_l|^2 (real and imaginary parts each sigma^2 / 2).
//
// Amplitude model: once the IRF is calibrated the a_k are real
// reflectivities (AmplitudeModel::kReal, parameters theta = (t_1..t_P,
// a_1..a_P)); kComplex frees a phase per path (theta = (t, Re a, Im a)).
// The Fisher information is J = (2 / sigma^2) Re(D^H D), D = d mu / d theta,
// and the bound on the depth of path k is var(d_k) >= (c/2)^2 [J^-1]_{t_k t_k}.
// The functions return the square root of that bound, a standard deviation
// in metres, directly comparable with a depth RMSE.
//
// SNR definition (used by the bound and by every Monte Carlo experiment of
// the project): the per-coefficient power of the strongest path over the
// complex noise variance,
//
//   SNR = max_k |a_k|^2 / sigma^2,   SNR_dB = 10 log10(SNR).
//
// It does not depend on how the paths interfere, so one SNR means one noise
// level for every geometry (see SinglePathDepthBound for P = 1).

#include <span>
#include <vector>

#include "tof/frequency_plan.h"
#include "tof/status.h"

namespace tof {

enum class AmplitudeModel {
  kReal,     // a_k real (calibrated IRF): P delays + P amplitudes
  kComplex,  // a_k complex: P delays + 2P real amplitude components
};

// sigma^2 = max_k |a_k|^2 / 10^(snr_db / 10). Errors: no amplitudes, all
// zero, or non-finite snr_db / amplitudes.
StatusOr<double> NoiseVarianceForSnr(double snr_db,
                                     std::span<const double> amplitudes);

// Square root of the CRLB on each path's depth, metres, in the order given.
// `depths_m` and `amplitudes` have one entry per path (P >= 1); amplitudes
// are the real a_k (for kComplex: the amplitudes at zero phase; the depth
// bound depends only on the paths' relative phases, and real inputs give
// relative phases 0 or pi).
// Errors (INVALID_ARGUMENT / OUT_OF_RANGE): size mismatch, P = 0, more
// parameters than the 2N real observations, non-finite input, sigma^2 <= 0,
// or a singular Fisher matrix (coincident depths, a zero amplitude); the
// message names which.
StatusOr<std::vector<double>> DepthCramerRaoBound(
    const FrequencyPlan& plan,
    std::span<const double> depths_m,
    std::span<const double> amplitudes,
    double noise_variance,
    AmplitudeModel model = AmplitudeModel::kReal);

// Same at an SNR in dB (definition above).
StatusOr<std::vector<double>> DepthCramerRaoBoundAtSnr(
    const FrequencyPlan& plan,
    std::span<const double> depths_m,
    std::span<const double> amplitudes,
    double snr_db,
    AmplitudeModel model = AmplitudeModel::kReal);

// Closed form for one path of amplitude a (the general bound must agree):
//   kReal:    J_tt = (2 a^2 / sigma^2) sum_l w_l^2 (d mu/d a and d mu/d t are
//             orthogonal in the real inner product), so
//             std(d) >= (c/2) sigma / (a sqrt(2 sum_l w_l^2));
//   kComplex: the free phase couples with the delay, leaving
//             std(d) >= (c/2) sigma / (a sqrt(2 (sum w_l^2 - (sum w_l)^2/N))).
// For l = 1..16 the real-amplitude bound is sqrt(1496/340) = 2.1x tighter:
// the absolute phase of every coefficient carries delay information once the
// amplitudes are known to be real. Returns NaN for a == 0 or sigma^2 <= 0.
double SinglePathDepthBound(const FrequencyPlan& plan,
                            double amplitude,
                            double noise_variance,
                            AmplitudeModel model = AmplitudeModel::kReal);

}  // namespace tof
