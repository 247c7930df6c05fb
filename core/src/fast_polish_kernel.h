#pragma once
// Internal: the structure-of-arrays batch kernel behind PolishBatch (see
// tof/fast_polish.h for the contract and path_polish.h for the method).
//
// One call polishes kFastPolishLanes pixels with the same path count P at
// once: real amplitudes, variable projection, Levenberg-Marquardt with
// Kaufman's Jacobian and residual restarts, every step a kFastPolishLanes-
// wide vector operation with per-lane masks instead of branches. Like the
// fast matrix pencil kernel, the source (fast_polish_kernel.inc) is compiled
// once per instruction set (generic x86-64, AVX2+FMA, AVX-512), each variant
// in its own namespace, and picked at run time.

namespace tof::internal {

inline constexpr int kFastPolishLanes = 8;             // pixels per batch
inline constexpr int kFastPolishMaxCoefficients = 32;  // N
inline constexpr int kFastPolishMaxPaths = 3;          // P

// Everything a batch shares: the uniform plan l_i = l0 + i h (i = 0..N-1),
// the options of PolishOptions, and the restart periodogram's twiddles.
struct FastPolishShape {
  int coefficients = 0;    // N, 1..kFastPolishMaxCoefficients
  int paths = 0;           // P, 1..kFastPolishMaxPaths, P <= N
  int first_harmonic = 0;  // l0 >= 1
  int harmonic_step = 0;   // h >= 1 (l0 for N = 1)
  // Phase per metre of depth of harmonic 1: 2 w0 / c = 4 pi f0 / c, rad/m,
  // so exp(-j w_l t) = exp(-j l base_wavenumber d).
  double base_wavenumber = 0;
  double range_m = 0;  // plan.unambiguous_range_m()
  // PolishOptions (validated by the caller).
  int max_iterations = 0;
  double depth_tolerance_m = 0;
  double initial_damping = 0;
  int residual_restarts = 0;
  double restart_significance = 0;  // 0: every round runs
  // Restart grid: G = kRestartGridPerFrequency * N depths g range / G. On a
  // uniform plan the periodogram |sum_i r_i exp(+j w_{l_i} t_g)| equals
  // |sum_i r_i exp(+j 2 pi (i m g mod G) / G)| with m = h / gcd(l): a
  // zero-padded DFT whose twiddles exp(+j 2 pi u / G), u = 0..G-1, are
  // tabulated here once (no sine or cosine per grid point).
  int grid = 0;                        // G
  int grid_stride = 0;                 // m
  const double* twiddle_re = nullptr;  // G entries
  const double* twiddle_im = nullptr;
};

// Per-batch input and output, lane-minor: value[i][lane].
struct alignas(64) FastPolishBatch {
  // Input: the coefficients X_{l_i}, i = 0..N-1 (plan order).
  double x_re[kFastPolishMaxCoefficients][kFastPolishLanes];
  double x_im[kFastPolishMaxCoefficients][kFastPolishLanes];
  // In: the starting depths (finite), metres. Out, where replaced: the
  // polished depths, neither wrapped nor sorted.
  double depth[kFastPolishMaxPaths][kFastPolishLanes];
  // Out, where replaced: |a_k| and ||X - V a|| / ||X||.
  double amplitude[kFastPolishMaxPaths][kFastPolishLanes];
  double residual[kFastPolishLanes];
  // Out: 1 where the polished paths replace the start, 0 where the start is
  // kept (the contract of PolishPaths: no improvement, degenerate start, no
  // signal), -1 where the kernel cannot follow the reference (a phase too
  // large for its argument reduction, a non-finite intermediate) and the
  // pixel must be polished by PolishPaths.
  double outcome[kFastPolishLanes];
};

using FastPolishKernel = void (*)(const FastPolishShape& shape,
                                  FastPolishBatch* batch);

// Variants (defined in fast_polish_kernel_<isa>.cc).
void FastPolishKernelGeneric(const FastPolishShape& shape,
                             FastPolishBatch* batch);
void FastPolishKernelAvx2(const FastPolishShape& shape, FastPolishBatch* batch);
void FastPolishKernelAvx512(const FastPolishShape& shape,
                            FastPolishBatch* batch);

}  // namespace tof::internal
