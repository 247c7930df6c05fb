#pragma once
// Internal: the structure-of-arrays batch kernel behind
// FastMatrixPencilEstimator (see tof/fast_matrix_pencil.h for the method).
//
// One call solves kFastMpLanes macro-pixels at once, in slices as wide as
// the instruction set's vector registers (8 lanes with AVX-512, 4 with AVX2,
// 2 with SSE2); every arithmetic step is one vector operation per slice. The
// same source (fast_matrix_pencil_kernel.inc) is compiled once per
// instruction set (generic x86-64, AVX2+FMA, AVX-512) and the best one the
// CPU supports is picked at run time, so a default (portable) build still
// uses wide vectors.
// Each instruction-set variant lives in its own namespace, so no inline
// function compiled for a wider ISA can leak into the generic code path.

namespace tof::internal {

inline constexpr int kFastMpLanes = 8;             // pixels per batch
inline constexpr int kFastMpMaxCoefficients = 32;  // N
inline constexpr int kFastMpMaxPaths = 3;          // P solved in closed form
// Subspace iterations of a first call, and of a resumed one.
inline constexpr int kFastMpMaxSubspaceIterations = 6;
inline constexpr int kFastMpMaxResumeIterations = 12;
// Hankel column counts n = L + 1 up to this keep their Gram matrix S for
// the re-solve with a smaller path count (N <= 32 with L = N / 2 gives
// n <= 17); its upper triangle has n (n + 1) / 2 entries.
inline constexpr int kFastMpMaxKeptGramColumns = 17;
inline constexpr int kFastMpMaxKeptGramEntries =
    kFastMpMaxKeptGramColumns * (kFastMpMaxKeptGramColumns + 1) / 2;

struct FastMpShape {
  int coefficients = 0;  // N (uniform plan), 2 <= N <= kFastMpMaxCoefficients
  int pencil = 0;        // L, P <= L <= N - 1, 2 (N - L) >= P
  int paths = 0;         // P, 1..kFastMpMaxPaths
  // Optional N x N transform T (row-major real and imaginary planes): the
  // kernel then solves for T y instead of y. Null: identity.
  const double* transform_re = nullptr;
  const double* transform_im = nullptr;
  // Also output the top-P eigenvalues (for the path-count rule).
  bool eigenvalues = false;
  // With eigenvalues: the path-count rule's threshold on singular-value
  // ratios s_k / s_1 (path_count.h); the iteration stops early on lanes it
  // can prove to have fewer than P paths by that rule (fewer_paths).
  double count_threshold = 0;
  // Skip the subspace iteration: the exact top-P eigenvectors of S by cyclic
  // Jacobi, for pixels whose iteration did not converge in an earlier call.
  bool exact = false;
  // Start the iteration from batch->basis (where an earlier call left an
  // unconverged lane) and allow kFastMpMaxResumeIterations more iterations.
  bool resume = false;
  // A re-solve with fewer paths than an earlier call on the same pixels
  // (same coefficients, same L): S is read from batch->gram instead of being
  // built, and the iteration starts from batch->basis, the leading P columns
  // of the earlier call's iterate (with orthogonal iteration from the fixed
  // start these are exactly where P columns on their own would be), with a
  // first call's iteration cap. Requires L + 1 <= kFastMpMaxKeptGramColumns.
  bool reuse_gram = false;
};

// True when a call of this shape leaves S (batch->gram) and its iterate
// (batch->basis) for a re-solve of its lanes with fewer paths
// (FastMpShape::reuse_gram): it counts paths, with P > 1, on a Hankel of at
// most kFastMpMaxKeptGramColumns columns.
inline bool FastMpKeepsGram(const FastMpShape& shape) {
  return shape.eigenvalues && shape.paths > 1 &&
         shape.pencil + 1 <= kFastMpMaxKeptGramColumns;
}

// Per-batch input and output, lane-minor: value[i][lane].
struct alignas(64) FastMpBatch {
  // Input: the coefficients y_i = X_{l_i}, i = 0..N-1 (plan order).
  // Output: the coefficients solved for (T y with a transform), so a later
  // call on the same pixels can run without the transform.
  double y_re[kFastMpMaxCoefficients][kFastMpLanes];
  double y_im[kFastMpMaxCoefficients][kFastMpLanes];
  // Output per path k: the angle in [-pi, pi] of the unit-modulus
  // shift-invariance eigenvalue u_k = exp(+j s w0 t_k) (the delay phase
  // s w0 t_k modulo 2 pi), the amplitude magnitude |a_k| of the
  // least-squares fit, and per lane the relative residual ||y - V a|| / ||y||.
  double root_phase[kFastMpMaxPaths][kFastMpLanes];
  double amplitude[kFastMpMaxPaths][kFastMpLanes];
  double residual[kFastMpLanes];
  // With shape.eigenvalues: the P largest eigenvalues of S (descending);
  // the forward-backward Hankel's singular values are sqrt(2 * eigenvalue).
  double eigenvalue[kFastMpMaxPaths][kFastMpLanes];
  // 1 when the lane was solved. 0 when it was not, because:
  //  - count_bound < P: the path-count rule gives at most count_bound
  //    paths for certain (its iterate's Rayleigh quotients bound the
  //    eigenvalues: see the kernel); re-solve with that P (and count again);
  //  - unconverged = 1: the subspace iteration did not converge (clustered
  //    eigenvalues, e.g. fewer paths than P with a fixed P); re-solve with
  //    shape.exact;
  //  - otherwise the lane is degenerate (no signal, rank-deficient subspace,
  //    root finder not converged, coinciding roots) and must be solved by
  //    the reference.
  double solved[kFastMpLanes];
  double count_bound[kFastMpLanes];  // P when nothing was proven
  double unconverged[kFastMpLanes];
  // In/out: the orthonormal iterate, P columns of L + 1 entries: written for
  // calls that leave some lane unconverged or that count paths (P > 1),
  // read with shape.resume and shape.reuse_gram.
  double basis[kFastMpMaxPaths][kFastMpMaxCoefficients][kFastMpLanes];
  // In/out: the upper triangle of S, row by row (S_00, S_01, .., S_0L,
  // S_11, ..): written by calls that count paths (P > 1) when
  // L + 1 <= kFastMpMaxKeptGramColumns, read with shape.reuse_gram.
  double gram[kFastMpMaxKeptGramEntries][kFastMpLanes];
  // Diagnostics: subspace iterations the batch ran (its slowest slice of
  // vector-width lanes).
  int subspace_iterations;
};

using FastMpKernel = void (*)(const FastMpShape& shape, FastMpBatch* batch);

// Variants (defined in fast_matrix_pencil_kernel_<isa>.cc).
void FastMpKernelGeneric(const FastMpShape& shape, FastMpBatch* batch);
void FastMpKernelAvx2(const FastMpShape& shape, FastMpBatch* batch);
void FastMpKernelAvx512(const FastMpShape& shape, FastMpBatch* batch);

// The variant to run; `isa_name` receives "avx512", "avx2" or "generic".
// AVX-512 when the CPU has it, else generic; the environment variable
// TOF_FAST_MP_ISA (same spellings) requests one, for measurements and tests.
FastMpKernel SelectFastMpKernel(const char** isa_name);

}  // namespace tof::internal
