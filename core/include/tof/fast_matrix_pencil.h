#pragma once
// A fast forward-backward matrix pencil: the same estimator as
// MakeMatrixPencilEstimator (same pencil parameter, same signal subspace,
// same shift-invariance least squares, same output contract), computed for
// many pixels at once with a structure-of-arrays kernel:
//  - the real-valued (unitary) form of the centro-Hermitian Gram matrix of
//    the forward-backward Hankel, (L+1) x (L+1) real symmetric;
//  - its rank-P dominant subspace by a few orthogonal iterations, with a
//    Rayleigh-Ritz residual test instead of a full SVD;
//  - the P x P shift-invariance eigenvalues in closed form (P = 1, 2) or by
//    Durand-Kerner iteration on the cubic (P = 3);
//  - amplitudes from the P x P normal equations; no allocation per pixel;
//  - the automatic path count (estimate_path_count) from the same top-P
//    eigenvalues (singular values sqrt(2 lambda)), then the pencil re-solved
//    with that count on the same Hankel;
//  - 8 pixels per vector batch, compiled for generic x86-64, AVX2 and
//    AVX-512; AVX-512 is used at run time where the CPU has it.
// Pixels the kernel cannot solve to its tolerance (no signal, fewer distinct
// paths than asked for, subspace not converged, coinciding roots), and
// configurations outside its scope (P > 3, N > 32),
// are solved by the reference implementation, so every pixel gets the
// reference's answer to within the kernel's tolerance.
//
// Agreement with the reference (tests/core/fast_matrix_pencil_test.cc):
// noise-free depths within 1e-6 m, amplitudes and residuals within 1e-6
// relative; on noisy data the depth RMSE within 5 % of the reference's.

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

#include "tof/estimator.h"
#include "tof/matrix_pencil.h"

namespace tof {

// Counters since construction (all calls, all threads).
struct FastMatrixPencilStats {
  std::uint64_t pixels = 0;            // pixels estimated
  std::uint64_t reference_pixels = 0;  // of those, solved by the reference
  // 8-pixel batches run with the exact Jacobi eigensolver: pixels whose
  // subspace iteration did not converge (clustered eigenvalues), gathered
  // across each EstimateBatch call.
  std::uint64_t exact_eigensolver_batches = 0;
};

class FastMatrixPencilEstimator : public Estimator {
 public:
  // Estimates every column of `x` (N x count, plan order) into out[0..count).
  // Errors as Estimate (wrong row count, non-finite coefficient: the message
  // names the column), plus out.size() != x.cols(). On error `out` holds
  // partial results.
  virtual Status EstimateBatch(const Eigen::Ref<const PhasorMatrix>& x,
                               int max_paths,
                               std::span<PixelPaths> out) const = 0;
  // EstimateBatch on (transform * x) without forming the product: the N x N
  // transform (the self-compensation C of eq. 19/21, composed with the IRF
  // gains) is applied inside the kernel, in registers. With `transformed`
  // (N x x.cols(), column-major, x's column order), the product the
  // estimates were solved for is also written there, for a later stage on
  // the same coefficients (polishing) at no extra matrix product. Errors as
  // EstimateBatch, plus a transform that is not N x N or not finite.
  virtual Status EstimateBatchTransformed(
      const PhasorMatrix& transform,
      const Eigen::Ref<const PhasorMatrix>& x,
      int max_paths,
      std::span<PixelPaths> out,
      Complex* transformed = nullptr) const = 0;
  // The instruction set the batch kernel runs with: "avx512", "avx2" or
  // "generic" (chosen at construction; TOF_FAST_MP_ISA=generic|avx2|avx512
  // caps it).
  virtual std::string_view kernel_isa() const = 0;
  virtual FastMatrixPencilStats stats() const = 0;
};

// Same preconditions and errors as MakeMatrixPencilEstimator. name() is
// "matrix-pencil", like the reference (it is the same method).
StatusOr<std::unique_ptr<FastMatrixPencilEstimator>>
MakeFastMatrixPencilEstimator(const FrequencyPlan& plan,
                              const MatrixPencilOptions& options = {});

}  // namespace tof
