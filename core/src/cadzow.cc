#include "tof/cadzow.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

namespace tof {

Status ValidateCadzow(const FrequencyPlan& plan, const CadzowOptions& options) {
  const int n = plan.size();
  const int step = plan.HarmonicStep();
  if (step == 0 || plan.harmonic(0) != step) {
    return InvalidArgument(
        "cadzow: the frequency plan must be l = s, 2s, ..., Ns (uniform, "
        "starting at its step) so that X_{-L..L} is complete except X_0");
  }
  if (options.iterations < 1) {
    return InvalidArgument("cadzow: iterations " +
                           std::to_string(options.iterations) + " must be >= 1");
  }
  if (options.rank < 1 || options.rank > n) {
    return InvalidArgument("cadzow: rank " + std::to_string(options.rank) +
                           " is not in [1, " + std::to_string(n) + "]");
  }
  return Status::Ok();
}

void CadzowDenoise(const CadzowOptions& options, Eigen::Ref<PhasorVector> x) {
  const int n = static_cast<int>(x.size());
  const int size = n + 1;  // T is (L+1) x (L+1), L = N
  // seq[m] = X_m for m = 0..L; X_0 is the missing DC sample.
  PhasorVector seq(size);
  double dc = 0;
  for (int l = 0; l < n; ++l) dc = std::max(dc, std::abs(x[l]));
  seq[0] = dc;
  seq.tail(n) = x;

  PhasorMatrix t(size, size);
  Eigen::SelfAdjointEigenSolver<PhasorMatrix> eig;
  std::vector<int> order(size);
  for (int iter = 0; iter < options.iterations; ++iter) {
    // Hermitian Toeplitz: T(i, j) = X_{i-j}, X_{-m} = conj(X_m).
    for (int i = 0; i < size; ++i) {
      for (int j = 0; j < size; ++j) {
        t(i, j) = i >= j ? seq[i - j] : std::conj(seq[j - i]);
      }
    }
    // Rank-P projection: the P eigenpairs of largest |lambda| (the SVD of a
    // Hermitian matrix).
    eig.compute(t);
    const Eigen::VectorXd& lambda = eig.eigenvalues();
    std::iota(order.begin(), order.end(), 0);
    std::partial_sort(order.begin(), order.begin() + options.rank, order.end(),
                      [&](int a, int b) {
                        return std::abs(lambda[a]) > std::abs(lambda[b]);
                      });
    PhasorMatrix low_rank = PhasorMatrix::Zero(size, size);
    for (int k = 0; k < options.rank; ++k) {
      const auto u = eig.eigenvectors().col(order[k]);
      low_rank.noalias() += lambda[order[k]] * (u * u.adjoint());
    }
    // Toeplitz projection: average each lower diagonal (i - j = m).
    for (int m = 0; m < size; ++m) {
      Complex sum = 0;
      for (int j = 0; j + m < size; ++j) sum += low_rank(j + m, j);
      seq[m] = sum / static_cast<double>(size - m);
    }
    seq[0] = seq[0].real();  // the DC term of a real response is real
  }
  x = seq.tail(n);
}

}  // namespace tof
