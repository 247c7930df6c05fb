#include "tof/matrix_pencil.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <string>

#include "estimator_support.h"
#include "tof/path_count.h"
#include "tof/units.h"

namespace tof {
namespace {

int MaxPencilPaths(int n) { return std::max(1, (2 * n) / 3); }

PhasorMatrix ForwardBackwardHankel(const Eigen::Ref<const PhasorVector>& x,
                                   int pencil) {
  const int n = static_cast<int>(x.size());
  const int rows = n - pencil;
  PhasorMatrix y(2 * rows, pencil + 1);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j <= pencil; ++j) {
      y(i, j) = x[i + j];                            // forward
      y(rows + i, j) = std::conj(x[n - 1 - i - j]);  // backward
    }
  }
  return y;
}

class MatrixPencilEstimator final : public Estimator {
 public:
  MatrixPencilEstimator(FrequencyPlan plan, MatrixPencilOptions options)
      : plan_(std::move(plan)), options_(options) {
    step_ = plan_.HarmonicStep();
    if (plan_.size() == 1) step_ = plan_.harmonic(0);
    shift_period_s_ = 1.0 / (step_ * plan_.base_frequency_hz());
  }

  std::string_view name() const override { return "matrix-pencil"; }
  int max_supported_paths() const override {
    return MaxPencilPaths(plan_.size());
  }

  Status Estimate(const Eigen::Ref<const PhasorVector>& x,
                  int max_paths,
                  PixelPaths* out) const override {
    TOF_RETURN_IF_ERROR(internal::CheckEstimateInput(
        name(), x, plan_.size(), max_paths, max_supported_paths()));
    *out = PixelPaths{};
    if (x.norm() == 0) return Status::Ok();  // no return signal
    const int n = plan_.size();
    if (n == 1) {
      // One coefficient: the pencil degenerates to its phase (= baseline).
      out->count = 1;
      out->depth_m[0] = DelayToDepth(internal::WrapDelay(
          -std::arg(x[0]) / plan_.angular_frequency(0), shift_period_s_));
      internal::FitAmplitudes(plan_, x, true, out);
      return Status::Ok();
    }
    const int pencil = internal::ChoosePencilParameter(
        options_.pencil_parameter, n, max_paths);
    const PhasorMatrix y = ForwardBackwardHankel(x, pencil);
    Eigen::JacobiSVD<PhasorMatrix> svd(y, Eigen::ComputeThinV);
    const Eigen::VectorXd& sv = svd.singularValues();

    int p = max_paths;
    if (options_.estimate_path_count) {
      p = EstimatePathCount(std::span<const double>(sv.data(), sv.size()),
                            max_paths,
                            options_.path_count_threshold);
      if (p == 0) return Status::Ok();
    }
    // Rows of y span [1, z, ..., z^L] z^i; they are combinations of the
    // conjugated right singular vectors, so W = conj(V_P) = Z B and the
    // shift W_down = W_up B^-1 diag(z) B.
    const PhasorMatrix w = svd.matrixV().leftCols(p).conjugate();
    const PhasorMatrix w_up = w.topRows(pencil);
    const PhasorMatrix w_down = w.bottomRows(pencil);
    const PhasorMatrix shift =
        w_up.completeOrthogonalDecomposition().solve(w_down);
    Eigen::ComplexEigenSolver<PhasorMatrix> eig(shift, false);
    if (eig.info() != Eigen::Success) {
      return Internal("matrix-pencil: eigenvalue solver did not converge");
    }
    // z = exp(-j s w0 t)  ->  t = -arg(z) / (s w0), wrapped into one period.
    const double step_w = kTwoPi * step_ * plan_.base_frequency_hz();
    out->count = p;
    for (int k = 0; k < p; ++k) {
      const double t = internal::WrapDelay(
          -std::arg(eig.eigenvalues()[k]) / step_w, shift_period_s_);
      out->depth_m[k] = DelayToDepth(t);
    }
    SortPathsByDepth(out);
    internal::FitAmplitudes(plan_, x, /*set_amplitudes=*/true, out);
    return Status::Ok();
  }

 private:
  FrequencyPlan plan_;
  MatrixPencilOptions options_;
  int step_ = 1;
  double shift_period_s_ = 0;
};

}  // namespace

std::vector<double> ForwardBackwardHankelSingularValues(
    const Eigen::Ref<const PhasorVector>& x, int pencil_parameter) {
  const int n = static_cast<int>(x.size());
  if (n < 2 || pencil_parameter < 1 || pencil_parameter >= n) return {};
  Eigen::JacobiSVD<PhasorMatrix> svd(
      ForwardBackwardHankel(x, pencil_parameter));
  const Eigen::VectorXd& s = svd.singularValues();
  return std::vector<double>(s.data(), s.data() + s.size());
}

StatusOr<std::unique_ptr<Estimator>> MakeMatrixPencilEstimator(
    const FrequencyPlan& plan, const MatrixPencilOptions& options) {
  if (plan.size() > 1 && !plan.IsUniform()) {
    return InvalidArgument(
        "matrix-pencil: the frequency plan must be uniformly spaced "
        "(harmonics l0 + k s); the pencil needs shift invariance");
  }
  if (options.pencil_parameter < 0 ||
      (options.pencil_parameter > 0 &&
       options.pencil_parameter >= plan.size())) {
    return InvalidArgument("matrix-pencil: pencil_parameter " +
                           std::to_string(options.pencil_parameter) +
                           " must be 0 (automatic) or in [1, N-1]");
  }
  if (!(options.path_count_threshold > 0 && options.path_count_threshold < 1)) {
    return InvalidArgument("matrix-pencil: path_count_threshold " +
                           std::to_string(options.path_count_threshold) +
                           " must be in (0, 1)");
  }
  return std::unique_ptr<Estimator>(new MatrixPencilEstimator(plan, options));
}

}  // namespace tof
