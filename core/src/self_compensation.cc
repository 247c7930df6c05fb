#include "tof/self_compensation.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <numeric>
#include <string>

#include "short_number.h"

namespace tof {
namespace {

using internal::ShortNumber;

Status CheckSweep(const FrequencyPlan& plan,
                  const PhasorMatrix& measured,
                  const std::vector<double>& delays_s) {
  if (measured.rows() != plan.size()) {
    return InvalidArgument(
        "self-compensation: sweep has " + std::to_string(measured.rows()) +
        " frequency rows, plan has " + std::to_string(plan.size()));
  }
  if (measured.cols() != static_cast<Eigen::Index>(delays_s.size())) {
    return InvalidArgument("self-compensation: sweep has " +
                           std::to_string(measured.cols()) + " columns but " +
                           std::to_string(delays_s.size()) + " delays");
  }
  if (measured.cols() < plan.size()) {
    return InvalidArgument(
        "self-compensation: " + std::to_string(measured.cols()) +
        " sweep delays are fewer than the " + std::to_string(plan.size()) +
        " frequencies");
  }
  if (!measured.allFinite()) {
    return InvalidArgument("self-compensation: sweep holds NaN or Inf");
  }
  for (std::size_t k = 0; k < delays_s.size(); ++k) {
    if (!std::isfinite(delays_s[k])) {
      return InvalidArgument("self-compensation: delay " + std::to_string(k) +
                             " is not finite");
    }
  }
  return Status::Ok();
}

// InvalidArgument naming `name` and what its singularity means, unless the
// Gram matrix (Hermitian, positive semi-definite) has a reciprocal condition
// number of at least kMinReciprocalCondition.
Status CheckNotSingular(const PhasorMatrix& gram,
                        const char* name,
                        const char* meaning) {
  Eigen::SelfAdjointEigenSolver<PhasorMatrix> eig(gram, Eigen::EigenvaluesOnly);
  const double hi = eig.eigenvalues().maxCoeff();
  const double lo = eig.eigenvalues().minCoeff();
  if (!(hi > 0) || lo / hi < kMinReciprocalCondition) {
    return InvalidArgument(std::string("self-compensation: ") + name +
                           " is singular (reciprocal condition " +
                           ShortNumber(hi > 0 ? lo / hi : 0.0) + "); " +
                           meaning);
  }
  return Status::Ok();
}

// C = Phi_I W Phi_l^* (Phi_l W Phi_l^*)^-1 with diagonal weights w (all ones
// for eq. 19, where it equals Phi_I pinv(Phi_l) for a full-row-rank Phi_l).
StatusOr<PhasorMatrix> WeightedCompensation(const FrequencyPlan& plan,
                                            const PhasorMatrix& measured,
                                            const std::vector<double>& delays_s,
                                            const Eigen::VectorXd& w) {
  const PhasorMatrix ideal = IdealSensingMatrix(plan, delays_s);
  const PhasorMatrix weighted = measured * w.asDiagonal();  // Phi_l W
  const PhasorMatrix gram = weighted * measured.adjoint();  // Phi_l W Phi_l^*
  TOF_RETURN_IF_ERROR(CheckNotSingular(
      gram,
      "Phi_l W Phi_l^*",
      "the sweep does not excite every frequency independently"));
  // C gram = Phi_I W Phi_l^*  <=>  gram C^* = Phi_l W Phi_I^* (gram Hermitian).
  const PhasorMatrix rhs = weighted * ideal.adjoint();
  const PhasorMatrix c_adjoint = gram.ldlt().solve(rhs);
  PhasorMatrix c = c_adjoint.adjoint();
  if (!c.allFinite()) {
    return Internal("self-compensation: solve produced non-finite values");
  }
  return c;
}

}  // namespace

PhasorMatrix IdealSensingMatrix(const FrequencyPlan& plan,
                                const std::vector<double>& delays_s) {
  PhasorMatrix phi(plan.size(), static_cast<Eigen::Index>(delays_s.size()));
  for (int l = 0; l < plan.size(); ++l) {
    for (std::size_t k = 0; k < delays_s.size(); ++k) {
      phi(l, k) = std::polar(1.0, -plan.angular_frequency(l) * delays_s[k]);
    }
  }
  return phi;
}

StatusOr<PhasorMatrix> BuildSelfCompensation(
    const FrequencyPlan& plan,
    const PhasorMatrix& measured,
    const std::vector<double>& delays_s) {
  TOF_RETURN_IF_ERROR(CheckSweep(plan, measured, delays_s));
  // The delays must excite every frequency independently too (e.g. not all
  // equal): C maps onto the span of Phi_I, so a rank-deficient Phi_I gives a
  // compensation that sends every pixel to the same depths. (Not for eq. 21,
  // whose weights restrict Phi_I to the PDF's support on purpose.)
  const PhasorMatrix ideal = IdealSensingMatrix(plan, delays_s);
  TOF_RETURN_IF_ERROR(CheckNotSingular(
      ideal * ideal.adjoint(),
      "Phi_I Phi_I^*",
      "the sweep's delays do not excite every frequency independently (too "
      "few distinct delays over the period)"));
  return WeightedCompensation(
      plan, measured, delays_s, Eigen::VectorXd::Ones(measured.cols()));
}

StatusOr<std::vector<double>> PdfWeights(const std::vector<double>& pdf) {
  double total = 0;
  for (std::size_t k = 0; k < pdf.size(); ++k) {
    if (!std::isfinite(pdf[k]) || pdf[k] < 0) {
      return InvalidArgument("pdf: value " + std::to_string(k) +
                             " must be finite and >= 0");
    }
    total += pdf[k];
  }
  if (!(total > 0)) return InvalidArgument("pdf: all values are zero");
  std::vector<double> w(pdf.size());
  for (std::size_t k = 0; k < pdf.size(); ++k) {
    const double p = pdf[k] / total;
    w[k] = p < kPdfMaskThreshold ? 0.0 : std::sqrt(p);
  }
  return w;
}

StatusOr<PhasorMatrix> BuildPdfSelfCompensation(
    const FrequencyPlan& plan,
    const PhasorMatrix& measured,
    const std::vector<double>& delays_s,
    const std::vector<double>& pdf) {
  TOF_RETURN_IF_ERROR(CheckSweep(plan, measured, delays_s));
  if (pdf.size() != delays_s.size()) {
    return InvalidArgument("pdf: " + std::to_string(pdf.size()) +
                           " values for " + std::to_string(delays_s.size()) +
                           " sweep delays");
  }
  StatusOr<std::vector<double>> w = PdfWeights(pdf);
  if (!w.ok()) return w.status();
  const Eigen::VectorXd weights = Eigen::Map<const Eigen::VectorXd>(
      w->data(), static_cast<Eigen::Index>(w->size()));
  return WeightedCompensation(plan, measured, delays_s, weights);
}

Status ValidateCompensation(const PhasorMatrix& c,
                            int frequency_count,
                            bool invertible) {
  if (c.rows() != frequency_count || c.cols() != frequency_count) {
    return InvalidArgument("compensation matrix is " +
                           std::to_string(c.rows()) + "x" +
                           std::to_string(c.cols()) + ", expected " +
                           std::to_string(frequency_count) + "x" +
                           std::to_string(frequency_count));
  }
  if (!c.allFinite()) {
    return InvalidArgument("compensation matrix holds NaN or Inf");
  }
  const Eigen::VectorXd singular =
      Eigen::JacobiSVD<PhasorMatrix>(c).singularValues();
  const double hi = singular.maxCoeff();
  const double lo = singular.minCoeff();
  if (!(hi > 0)) return InvalidArgument("compensation matrix is zero");
  if (hi > kMaxCompensationGain) {
    return InvalidArgument(
        "compensation matrix has a gain (singular value) of " +
        ShortNumber(hi) + ", above the " + ShortNumber(kMaxCompensationGain) +
        " that keeps amplitudes representable");
  }
  if (invertible && lo / hi < kMinCompensationReciprocalCondition) {
    return InvalidArgument(
        "compensation matrix is singular or nearly so (smallest / largest "
        "singular value " +
        ShortNumber(lo / hi) + ", at least " +
        ShortNumber(kMinCompensationReciprocalCondition) + " needed)");
  }
  return Status::Ok();
}

Status ApplyCompensation(const PhasorMatrix& c, PhasorCube* cube) {
  TOF_RETURN_IF_ERROR(
      ValidateCompensation(c, cube->frequency_count(), /*invertible=*/false));
  cube->data = c * cube->data;
  return Status::Ok();
}

}  // namespace tof
