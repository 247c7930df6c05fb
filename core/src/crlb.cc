#include "tof/crlb.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <complex>
#include <string>

#include "tof/phasor_cube.h"
#include "tof/units.h"

namespace tof {
namespace {

// Fisher matrices whose reciprocal condition number falls below this are
// treated as singular (the parameters are not identifiable).
constexpr double kMinFisherReciprocalCondition = 1e-13;

Status CheckFinite(std::span<const double> values, const char* what) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      return InvalidArgument(std::string(what) + "[" + std::to_string(i) +
                             "] is not finite");
    }
  }
  return Status::Ok();
}

}  // namespace

StatusOr<double> NoiseVarianceForSnr(double snr_db,
                                     std::span<const double> amplitudes) {
  if (!std::isfinite(snr_db)) {
    return InvalidArgument("snr_db is not finite");
  }
  if (amplitudes.empty()) {
    return InvalidArgument("amplitudes is empty: the SNR needs a signal");
  }
  TOF_RETURN_IF_ERROR(CheckFinite(amplitudes, "amplitudes"));
  double strongest = 0.0;
  for (double a : amplitudes) strongest = std::max(strongest, std::abs(a));
  if (strongest == 0.0) {
    return InvalidArgument("all amplitudes are zero: the SNR is undefined");
  }
  return strongest * strongest / std::pow(10.0, snr_db / 10.0);
}

StatusOr<std::vector<double>> DepthCramerRaoBound(
    const FrequencyPlan& plan,
    std::span<const double> depths_m,
    std::span<const double> amplitudes,
    double noise_variance,
    AmplitudeModel model) {
  const int paths = static_cast<int>(depths_m.size());
  const int n = plan.size();
  if (paths == 0) return InvalidArgument("depths_m is empty: no paths");
  if (amplitudes.size() != depths_m.size()) {
    return InvalidArgument(
        "amplitudes has " + std::to_string(amplitudes.size()) +
        " entries but depths_m has " + std::to_string(paths));
  }
  TOF_RETURN_IF_ERROR(CheckFinite(depths_m, "depths_m"));
  TOF_RETURN_IF_ERROR(CheckFinite(amplitudes, "amplitudes"));
  if (!(noise_variance > 0.0) || !std::isfinite(noise_variance)) {
    return InvalidArgument("noise_variance must be finite and > 0, got " +
                           std::to_string(noise_variance));
  }
  const int per_path = model == AmplitudeModel::kReal ? 2 : 3;
  const int params = per_path * paths;
  if (params > 2 * n) {
    return OutOfRange(std::to_string(paths) + " paths need " +
                      std::to_string(params) +
                      " real parameters but the plan gives only " +
                      std::to_string(2 * n) + " real observations");
  }

  // D (N x params), columns: [d/dt_1..d/dt_P, d/da_1..] (+ d/d(Im a) for
  // kComplex). Delays in seconds.
  Eigen::MatrixXcd d(n, params);
  const Complex j(0.0, 1.0);
  for (int k = 0; k < paths; ++k) {
    const double t = DepthToDelay(depths_m[k]);
    for (int l = 0; l < n; ++l) {
      const double w = plan.angular_frequency(l);
      const Complex z = std::polar(1.0, -w * t);
      d(l, k) = -j * w * amplitudes[k] * z;
      d(l, paths + k) = z;
      if (model == AmplitudeModel::kComplex) d(l, 2 * paths + k) = j * z;
    }
  }
  // Scale the delay columns to depth (d t / d d = 2 / c) so the Fisher matrix
  // is well conditioned in SI units: parameters become depths in metres.
  d.leftCols(paths) *= 2.0 / kSpeedOfLightMps;
  const Eigen::MatrixXd fisher =
      (2.0 / noise_variance) * (d.adjoint() * d).real();

  // Fisher matrices are symmetric positive semi-definite. Pivoted LDLT's
  // diagonal spans the same dynamic range as the eigenvalues (to within a
  // modest factor), so its smallest-to-largest pivot ratio tells
  // identifiable from singular.
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(fisher);
  const Eigen::VectorXd pivots = ldlt.vectorD();
  if (ldlt.info() != Eigen::Success ||
      !(pivots.minCoeff() >
        kMinFisherReciprocalCondition * pivots.cwiseAbs().maxCoeff())) {
    return InvalidArgument(
        "the Fisher information is singular: the paths are not identifiable "
        "(coincident depths or a zero amplitude)");
  }
  const Eigen::MatrixXd inverse =
      ldlt.solve(Eigen::MatrixXd::Identity(params, params));
  std::vector<double> bound(paths);
  for (int k = 0; k < paths; ++k) bound[k] = std::sqrt(inverse(k, k));
  return bound;
}

StatusOr<std::vector<double>> DepthCramerRaoBoundAtSnr(
    const FrequencyPlan& plan,
    std::span<const double> depths_m,
    std::span<const double> amplitudes,
    double snr_db,
    AmplitudeModel model) {
  StatusOr<double> sigma2 = NoiseVarianceForSnr(snr_db, amplitudes);
  if (!sigma2.ok()) return sigma2.status();
  return DepthCramerRaoBound(plan, depths_m, amplitudes, *sigma2, model);
}

double SinglePathDepthBound(const FrequencyPlan& plan,
                            double amplitude,
                            double noise_variance,
                            AmplitudeModel model) {
  if (amplitude == 0.0 || !(noise_variance > 0.0)) return std::nan("");
  double sum_w = 0.0;
  double sum_w2 = 0.0;
  for (int l = 0; l < plan.size(); ++l) {
    const double w = plan.angular_frequency(l);
    sum_w += w;
    sum_w2 += w * w;
  }
  double info = sum_w2;
  if (model == AmplitudeModel::kComplex) info -= sum_w * sum_w / plan.size();
  if (!(info > 0.0)) return std::nan("");
  return 0.5 * kSpeedOfLightMps * std::sqrt(noise_variance) /
         (std::abs(amplitude) * std::sqrt(2.0 * info));
}

}  // namespace tof
