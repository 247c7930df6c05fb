#pragma once
// Batched polishing: PolishPaths (tof/path_polish.h) for many pixels at once,
// the same model, options, errors and per-pixel contract, computed by a
// structure-of-arrays kernel (8 pixels per vector batch, compiled for generic
// x86-64, AVX2 and AVX-512; AVX-512 is used at run time where the CPU has
// it). The kernel runs the reference algorithm step for step (variable
// projection, Levenberg-Marquardt with Kaufman's Jacobian and Newton's
// Hessian, the same damping schedule and stopping rules, residual restarts
// on the same periodogram grid) with real amplitudes on uniform plans,
// N <= 32, P = 1..3:
//  - the P x P normal equations from per-frequency products (no 2N x P
//    matrices), one vector sincos per path per fit and power recurrences
//    over the frequencies;
//  - the restart periodogram as a zero-padded DFT with tabulated twiddles;
//  - each lane's LM as a masked state machine; no allocation per pixel.
// Everything else (complex amplitudes, P > 3, non-uniform plans, N > 32) and
// the lanes the kernel cannot follow (phases beyond its argument reduction)
// is polished by PolishPaths, so every pixel gets PolishPaths' answer to
// within rounding.
//
// Agreement with PolishPaths (tests/core/fast_polish_test.cc): noise-free
// depths within 1e-6 m of the truth; noisy data (30 / 40 dB, P = 1..3):
// depth RMSE within 5 % of PolishPaths' per path, and the same depths to
// within 1e-6 m in >= 95 % of pixels (the rest differ where rounding tips an
// LM or restart decision between nearly equal costs).

#include <span>
#include <string_view>

#include "tof/path_polish.h"
#include "tof/phasor_cube.h"
#include "tof/pixel_paths.h"

namespace tof {

// Polishes every column of x (N x count, plan order) with the paths in
// inout[i], as PolishPaths(plan, x.col(i), options, &inout[i]).
// Errors: those of PolishPaths for any pixel (the message names the pixel),
// x.rows() != N, or x.cols() != inout.size(). Every pixel is checked before
// any is polished, so on error `inout` is unchanged.
Status PolishBatch(const FrequencyPlan& plan,
                   const Eigen::Ref<const PhasorMatrix>& x,
                   const PolishOptions& options,
                   std::span<PixelPaths> inout);

// The instruction set PolishBatch's kernel runs with now: "avx512", "avx2"
// or "generic": the widest the CPU runs (AVX-512, else AVX2 + FMA, else
// generic), capped by the environment variable
// TOF_FAST_MP_ISA=generic|avx2|avx512 (shared with the fast matrix pencil),
// read at every call.
std::string_view PolishBatchKernelIsa();

}  // namespace tof
