#include "tof/cadzow.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

namespace tof {
namespace {

// Subspace-iteration budget per Cadzow iteration before the full
// eigensolver takes over, and its convergence test: the Rayleigh-Ritz
// residual ||T U - U Theta||_F below kResidualTolerance * ||T||_F, tight
// enough that the rank-P projection matches the full eigendecomposition's
// to ~1e-10 relative.
constexpr int kMaxSubspaceSteps = 8;
constexpr double kResidualTolerance = 1e-11;

// seq[m] = X_m for m = 0..L; X_0, the missing DC sample, starts at max |X_l|.
PhasorVector InitialSequence(const Eigen::Ref<PhasorVector>& x) {
  const int n = static_cast<int>(x.size());
  PhasorVector seq(n + 1);
  double dc = 0;
  for (int l = 0; l < n; ++l) dc = std::max(dc, std::abs(x[l]));
  seq[0] = dc;
  seq.tail(n) = x;
  return seq;
}

// Hermitian Toeplitz T(i, j) = X_{i-j}, X_{-m} = conj(X_m), from seq[m] = X_m.
void BuildToeplitz(const PhasorVector& seq, PhasorMatrix* t) {
  const int size = static_cast<int>(seq.size());
  for (int i = 0; i < size; ++i) {
    for (int j = 0; j < size; ++j) {
      (*t)(i, j) = i >= j ? seq[i - j] : std::conj(seq[j - i]);
    }
  }
}

// Toeplitz projection of the rank-P matrix U diag(theta) U^H without forming
// it: average each lower diagonal (i - j = m) into seq[m].
void AverageDiagonals(const PhasorMatrix& u,
                      const Eigen::VectorXd& theta,
                      PhasorVector* seq) {
  const int size = static_cast<int>(u.rows());
  for (int m = 0; m < size; ++m) {
    Complex sum = 0;
    for (int k = 0; k < u.cols(); ++k) {
      Complex s = 0;
      for (int j = 0; j + m < size; ++j) s += u(j + m, k) * std::conj(u(j, k));
      sum += theta[k] * s;
    }
    (*seq)[m] = sum / static_cast<double>(size - m);
  }
  (*seq)[0] = (*seq)[0].real();  // the DC term of a real response is real
}

// The P eigenpairs of largest |lambda| of the Hermitian t by the full
// eigensolver (the SVD of a Hermitian matrix).
void FullEigenpairs(const PhasorMatrix& t,
                    int rank,
                    PhasorMatrix* u,
                    Eigen::VectorXd* theta) {
  const Eigen::SelfAdjointEigenSolver<PhasorMatrix> eig(t);
  const Eigen::VectorXd& lambda = eig.eigenvalues();
  std::vector<int> order(t.rows());
  std::iota(order.begin(), order.end(), 0);
  std::partial_sort(
      order.begin(), order.begin() + rank, order.end(), [&](int a, int b) {
        return std::abs(lambda[a]) > std::abs(lambda[b]);
      });
  u->resize(t.rows(), rank);
  theta->resize(rank);
  for (int k = 0; k < rank; ++k) {
    u->col(k) = eig.eigenvectors().col(order[k]);
    (*theta)[k] = lambda[order[k]];
  }
}

// Refines the orthonormal u (size x P) towards the P eigenpairs of largest
// |lambda| of t by orthogonal iteration with Rayleigh-Ritz; true when the
// residual test passed (u, theta are then the Ritz pairs).
bool SubspaceEigenpairs(const PhasorMatrix& t,
                        PhasorMatrix* u,
                        Eigen::VectorXd* theta) {
  const double tolerance = kResidualTolerance * t.norm();
  const int rank = static_cast<int>(u->cols());
  PhasorMatrix y(t.rows(), rank);
  for (int step = 0; step < kMaxSubspaceSteps; ++step) {
    y.noalias() = t * (*u);
    // Rayleigh-Ritz: B = U^H T U, rotate U to its eigenvectors.
    const PhasorMatrix b = u->adjoint() * y;
    const Eigen::SelfAdjointEigenSolver<PhasorMatrix> small(b);
    std::vector<int> order(rank);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int c) {
      return std::abs(small.eigenvalues()[a]) >
             std::abs(small.eigenvalues()[c]);
    });
    PhasorMatrix w(rank, rank);
    theta->resize(rank);
    for (int k = 0; k < rank; ++k) {
      w.col(k) = small.eigenvectors().col(order[k]);
      (*theta)[k] = small.eigenvalues()[order[k]];
    }
    const PhasorMatrix ritz = (*u) * w;
    const PhasorMatrix ty = y * w;  // T times the Ritz vectors
    const double residual =
        (ty - ritz * theta->cast<Complex>().asDiagonal()).norm();
    if (residual <= tolerance) {
      *u = ritz;
      return true;
    }
    // Next iterate: orthonormal basis of T U.
    *u = Eigen::HouseholderQR<PhasorMatrix>(ty).householderQ() *
         PhasorMatrix::Identity(t.rows(), rank);
  }
  return false;
}

}  // namespace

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
                           std::to_string(options.iterations) +
                           " must be >= 1");
  }
  if (options.rank < 1 || options.rank > n) {
    return InvalidArgument("cadzow: rank " + std::to_string(options.rank) +
                           " is not in [1, " + std::to_string(n) + "]");
  }
  return Status::Ok();
}

void CadzowDenoise(const CadzowOptions& options, Eigen::Ref<PhasorVector> x) {
  const int n = static_cast<int>(x.size());
  PhasorVector seq = InitialSequence(x);
  PhasorMatrix t(n + 1, n + 1);  // T is (L+1) x (L+1), L = N
  PhasorMatrix u;
  Eigen::VectorXd theta;
  for (int iter = 0; iter < options.iterations; ++iter) {
    BuildToeplitz(seq, &t);
    // The rank-P projection: the first iteration by the full eigensolver;
    // later ones refine the previous eigenvectors (T changes little from one
    // iteration to the next), with the full eigensolver as the fallback.
    if (iter == 0 || !SubspaceEigenpairs(t, &u, &theta)) {
      FullEigenpairs(t, options.rank, &u, &theta);
    }
    AverageDiagonals(u, theta, &seq);
  }
  x = seq.tail(n);
}

void CadzowDenoiseReference(const CadzowOptions& options,
                            Eigen::Ref<PhasorVector> x) {
  const int n = static_cast<int>(x.size());
  const int size = n + 1;  // T is (L+1) x (L+1), L = N
  PhasorVector seq = InitialSequence(x);
  PhasorMatrix t(size, size);
  Eigen::SelfAdjointEigenSolver<PhasorMatrix> eig;
  std::vector<int> order(size);
  for (int iter = 0; iter < options.iterations; ++iter) {
    BuildToeplitz(seq, &t);
    // Rank-P projection: the P eigenpairs of largest |lambda| (the SVD of a
    // Hermitian matrix).
    eig.compute(t);
    const Eigen::VectorXd& lambda = eig.eigenvalues();
    std::iota(order.begin(), order.end(), 0);
    std::partial_sort(order.begin(),
                      order.begin() + options.rank,
                      order.end(),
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
