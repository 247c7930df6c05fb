#pragma once
// Internal: the structure-of-arrays batch kernel behind PolishBatch (see
// tof/fast_polish.h for the contract and path_polish.h for the method).
//
// One call polishes kFastPolishLanes pixels with the same path count P at
// once: real amplitudes, variable projection, Levenberg-Marquardt with
// Kaufman's Jacobian and Newton's Hessian, and residual restarts, every
// step a vector operation (over slices as wide as the instruction set's
// registers: 8, 4 or 2 lanes) with per-lane masks instead of branches.
//
// A pixel is polished in up to two calls (FastPolishStage): the descent
// from the start and the restart gate for every pixel, then the restart
// rounds for the pixels whose gate opened. The caller gathers those into
// full batches of their own, so a batch's restart descents run for eight
// pixels that need them instead of for the one or two lanes of a batch that
// do. Each lane's arithmetic is independent of the other lanes, so a pixel
// gets the same answer, bit for bit, whichever batch it lands in. Like the
// fast matrix pencil kernel, the source (fast_polish_kernel.inc) is compiled
// once per instruction set (generic x86-64, AVX2+FMA, AVX-512), each variant
// in its own namespace, and picked at run time.

namespace tof::internal {

inline constexpr int kFastPolishLanes = 8;             // pixels per batch
inline constexpr int kFastPolishMaxCoefficients = 32;  // N
inline constexpr int kFastPolishMaxPaths = 3;          // P
inline constexpr int kFastPolishRestartProbes = 2;     // kPolishRestartProbes

enum class FastPolishStage {
  // From the starting depths: the first descent, then the restart gate
  // (outcome 2: restarts pending, for a kRestarts call).
  kDescend,
  // From a kDescend call's pending state (the best depths, start_cost and
  // peak_depth it wrote): the restart rounds, then the final outcome.
  kRestarts,
};

// Everything a batch shares: the uniform plan l_i = l0 + i h (i = 0..N-1),
// the options of PolishOptions, and the restart periodogram's twiddles.
struct FastPolishShape {
  int coefficients = 0;  // N, 1..kFastPolishMaxCoefficients
  int paths = 0;         // P, 1..kFastPolishMaxPaths, P <= N
  FastPolishStage stage = FastPolishStage::kDescend;
  int first_harmonic = 0;  // l0 >= 1
  int harmonic_step = 0;   // h >= 1 (l0 for N = 1)
  // Phase per metre of depth of harmonic 1: 2 w0 / c = 4 pi f0 / c, rad/m,
  // so exp(-j w_l t) = exp(-j l base_wavenumber d).
  double base_wavenumber = 0;
  double range_m = 0;  // plan.unambiguous_range_m()
  // PolishOptions (validated by the caller).
  int max_iterations = 0;
  double depth_tolerance_m = 0;
  double depth_tolerance_sigma = 0;  // PolishOptions::depth_tolerance_sigma
  // kPolishRestartProbeSteps, kPolishRestartAbandonRatio (path_polish.h).
  int restart_probe_steps[kFastPolishRestartProbes] = {};
  double restart_abandon_ratio[kFastPolishRestartProbes] = {};
  double initial_damping = 0;
  int residual_restarts = 0;
  // Gate threshold in units of ||r||^2: PolishOptions::restart_coherence
  // times N. 0: every round runs.
  double restart_significance = 0;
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
  // In: the starting depths (finite), metres; for kRestarts, the best
  // depths the kDescend call wrote. Out, where replaced or pending: the
  // polished (best so far) depths, neither wrapped nor sorted.
  double depth[kFastPolishMaxPaths][kFastPolishLanes];
  // Out, where replaced: |a_k| and ||X - V a|| / ||X||.
  double amplitude[kFastPolishMaxPaths][kFastPolishLanes];
  double residual[kFastPolishLanes];
  // Pending state, out of kDescend and into kRestarts: the cost at the
  // starting depths (a replacement must beat it) and the depth of the
  // residual periodogram's peak that opened the gate, metres.
  double start_cost[kFastPolishLanes];
  double peak_depth[kFastPolishLanes];
  // Out: 1 where the polished paths replace the start, 0 where the start is
  // kept (the contract of PolishPaths: no improvement, degenerate start, no
  // signal), 2 (kDescend only) where restart rounds are pending, -1 where
  // the kernel cannot follow the reference (a phase too large for its
  // argument reduction, a non-finite intermediate) and the pixel must be
  // polished by PolishPaths from its start.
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
