// The batched polishing kernel, kFastPolishLanes pixels at a time.
// Included by fast_polish_kernel_<isa>.cc, which defines
// TOF_FAST_POLISH_NAMESPACE (a namespace unique to the instruction set),
// TOF_FAST_POLISH_ENTRY (the entry point declared in fast_polish_kernel.h)
// and TOF_FAST_POLISH_VECTOR_LANES (doubles per vector register).
// GCC/Clang vector extensions only (no Eigen, no std templates), so code
// compiled with wide-ISA flags cannot leak into other translation units.
//
// The algorithm is PolishPaths' (path_polish.cc) step for step, with real
// amplitudes; per pixel, with z_{iq} = exp(-j k_i d_q), k_i = (l0 + i h) k_1:
//  - Fit at depths d: A = [Re z; Im z] (2N x P), the Gram matrix
//    G_qr = sum_i Re(conj z_iq z_ir) and A^T b = Re sum_i conj(z_iq) X_i,
//    a = G^-1 A^T b by Cholesky (rejected, cost +inf, when a pivot is <= 0
//    or below 1e-12 of the largest, as the reference), then the explicit
//    residual r = X - sum_q a_q z_q and the cost ||r||^2.
//  - Kaufman's Jacobian J = A C - D with D_q = a_q dz_q/dd = -j k a_q z_q
//    and C = G^-1 A^T D, never formed: with M = A^T D,
//      M_qr = a_r sum_i k_i Im(conj z_iq z_ir),
//      (D^T D)_qr = a_q a_r sum_i k_i^2 Re(conj z_iq z_ir),
//      J^T J = D^T D - M^T G^-1 M,   J^T r = C^T A^T r - D^T r,
//      (D^T r)_q = -a_q sum_i k_i Im(conj z_iq r_i),
//    all from the same per-frequency products as G (P x P, no 2N x P
//    matrices), and Newton's curvature term (VarProKernel::Curvature)
//      T_q = a_q sum_i k_i^2 Re(conj z_iq r_i)
//          = a_q (sum_i k_i^2 Re(conj z_iq X_i) - sum_s a_s S2_qs).
//    Every fit computes them, so an accepted trial is ready for the next
//    LM iteration.
//  - z_iq by the power recurrence z_{i+1,q} = z_iq w_q^h from
//    w_q = exp(-j k_1 d_q): one vector sincos per path per fit.
//  - Levenberg-Marquardt as the reference (same damping schedule, same
//    acceptance, same stopping rules), each lane running its own state
//    machine under masks; the batch loops until every lane has stopped.
//  - Restarts: the residual periodogram on the reference's grid as a
//    zero-padded DFT with tabulated twiddles (see FastPolishShape; four
//    radix-2 FFTs when N is a power of two), gated per lane by the
//    reference's coherence test (peak power > restart_coherence * N *
//    ||r||^2). The gate closes the kDescend stage; the rounds themselves
//    run in a kRestarts call on the lanes whose gate opened
//    (FastPolishStage).
// Lanes whose phase exceeds the sincos argument reduction's range are
// returned with outcome -1 for the reference.

#include <cstring>

#include "fast_polish_kernel.h"
#include "polish_schedule.h"

namespace tof::internal {
namespace TOF_FAST_POLISH_NAMESPACE {
namespace {

#define TOF_FPK_INLINE inline __attribute__((always_inline))

// Lanes per vector: the width of the instruction set's registers
// (TOF_FAST_POLISH_VECTOR_LANES doubles, set by the including file). A
// batch of kFastPolishLanes pixels is polished as kFastPolishLanes / W
// slices of W lanes; as every lane's arithmetic is its own, the answers do
// not depend on W. (GCC 12 lowers generic vectors wider than the registers
// to memory round trips and scalar masks.)
constexpr int W = TOF_FAST_POLISH_VECTOR_LANES;
static_assert(kFastPolishLanes % W == 0, "a batch is a whole number of slices");
constexpr int kMaxN = kFastPolishMaxCoefficients;

typedef double Vec __attribute__((vector_size(W * sizeof(double))));
typedef long long Mask __attribute__((vector_size(W * sizeof(long long))));

// The reference's schedule (polish_schedule.h).
using internal::kDampingFactor;
using internal::kDampingFloor;
using internal::kMaxDamping;
using internal::kMinGramReciprocalCondition;
constexpr double kInf = __builtin_inf();
// Phases k_1 d beyond this (|d| > ~6e6 m) leave the two-term Cody-Waite
// reduction's exact range: the lane goes to the reference.
constexpr double kMaxPhase = 1e6;

// s in every lane, as a bare broadcast: s - 0 is s for every s, so the
// subtraction folds away. (Vec{} + s would keep an add, since
// -0.0 + 0.0 = +0.0.)
TOF_FPK_INLINE Vec Splat(double s) { return s - Vec{}; }
TOF_FPK_INLINE Vec Load(const double* p) {
  Vec v;
  std::memcpy(&v, p, sizeof(Vec));
  return v;
}
TOF_FPK_INLINE void Store(double* p, Vec v) { std::memcpy(p, &v, sizeof(Vec)); }
TOF_FPK_INLINE Vec Sqrt(Vec v) {
  Vec r;
  for (int i = 0; i < W; ++i) r[i] = __builtin_sqrt(v[i]);
  return r;
}
TOF_FPK_INLINE Vec Abs(Vec v) { return v < Splat(0.0) ? -v : v; }
TOF_FPK_INLINE Vec Max(Vec a, Vec b) { return a > b ? a : b; }
TOF_FPK_INLINE Vec Min(Vec a, Vec b) { return a < b ? a : b; }
TOF_FPK_INLINE bool Any(Mask m) {
  long long acc = 0;
  for (int i = 0; i < W; ++i) acc |= m[i];
  return acc != 0;
}
TOF_FPK_INLINE Mask None() { return Mask{} != Mask{}; }
// All-ones where v is finite (NaN and Inf give v - v != 0).
TOF_FPK_INLINE Mask Finite(Vec v) { return (v - v) == Splat(0.0); }

struct CVec {
  Vec re;
  Vec im;
};
TOF_FPK_INLINE CVec Mul(CVec a, CVec b) {
  return {a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re};
}
// conj(a) * b
TOF_FPK_INLINE CVec ConjMul(CVec a, CVec b) {
  return {a.re * b.re + a.im * b.im, a.re * b.im - a.im * b.re};
}
// w^e for a small integer e >= 1 (square and multiply).
TOF_FPK_INLINE CVec Power(CVec w, int e) {
  CVec result = w;
  CVec base = w;
  --e;
  while (e > 0) {
    if (e & 1) result = Mul(result, base);
    e >>= 1;
    if (e > 0) base = Mul(base, base);
  }
  return result;
}

// sin and cos of x (|x| < kMaxPhase), ~1 ulp: x = n pi/2 + r with a
// two-term Cody-Waite reduction (pi/2 = kPio2Hi + kPio2Lo, kPio2Hi with 33
// significant bits, so n kPio2Hi is exact), then the fdlibm minimax
// polynomials for sin and cos on |r| <= pi/4 and the quadrant n mod 4.
// Lanes outside the range are flagged in *bad.
TOF_FPK_INLINE void SinCos(Vec x, Vec* sin_x, Vec* cos_x, Mask* bad) {
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double kShifter = 6755399441055744.0;  // 1.5 * 2^52: rounds
  constexpr double kPio2Hi = 1.57079632673412561417e+00;
  constexpr double kPio2Lo = 6.07710050650619224932e-11;
  constexpr double kS1 = -1.66666666666666324348e-01;
  constexpr double kS2 = 8.33333333332248946124e-03;
  constexpr double kS3 = -1.98412698298579493134e-04;
  constexpr double kS4 = 2.75573137070700676789e-06;
  constexpr double kS5 = -2.50507602534068634195e-08;
  constexpr double kS6 = 1.58969099521155010221e-10;
  constexpr double kC1 = 4.16666666666666019037e-02;
  constexpr double kC2 = -1.38888888888741095749e-03;
  constexpr double kC3 = 2.48015872894767294178e-05;
  constexpr double kC4 = -2.75573143513906633035e-07;
  constexpr double kC5 = 2.08757232129817482790e-09;
  constexpr double kC6 = -1.13596475577881948265e-11;
  *bad |= ~(Abs(x) < Splat(kMaxPhase));
  const Vec safe = Abs(x) < Splat(kMaxPhase) ? x : Splat(0.0);
  const Vec shifted = safe * Splat(kTwoOverPi) + Splat(kShifter);
  const Vec n = shifted - Splat(kShifter);
  // The low mantissa bits of `shifted` hold n (two's complement).
  Mask quadrant;
  std::memcpy(&quadrant, &shifted, sizeof(Mask));
  const Vec r = (safe - n * Splat(kPio2Hi)) - n * Splat(kPio2Lo);
  const Vec z = r * r;
  const Vec sin_r =
      r + r * z *
              (Splat(kS1) +
               z * (Splat(kS2) +
                    z * (Splat(kS3) +
                         z * (Splat(kS4) + z * (Splat(kS5) + z * kS6)))));
  const Vec cos_r =
      Splat(1.0) - Splat(0.5) * z +
      z * z *
          (Splat(kC1) +
           z * (Splat(kC2) +
                z * (Splat(kC3) +
                     z * (Splat(kC4) + z * (Splat(kC5) + z * kC6)))));
  const Mask one = Mask{} + 1;
  const Mask two = Mask{} + 2;
  const Mask swap = (quadrant & one) != Mask{};
  const Vec s = swap ? cos_r : sin_r;
  const Vec c = swap ? sin_r : cos_r;
  *sin_x = (quadrant & two) != Mask{} ? -s : s;
  *cos_x = ((quadrant + one) & two) != Mask{} ? -c : c;
}

// kN > 0: the coefficient count fixed at compile time (the loops over the
// coefficients unroll); 0: n read from the shape.
template <int kN>
struct Context {
  // N: the compile-time count where there is one (so loops bounded by it
  // unroll), else the shape's.
  int Size() const { return kN > 0 ? kN : n; }
  int n = 0;  // the shape's N (LoadContext)
  int first_harmonic = 0;
  int harmonic_step = 0;
  double base_wavenumber = 0;
  double k[kMaxN];    // k_i = (l0 + i h) k_1, rad/m
  double k2_sum = 0;  // sum_i k_i^2
  Vec x_re[kMaxN];
  Vec x_im[kMaxN];
  Vec norm2;  // ||X||^2
};

// A fit at depths d with what the next LM iteration needs.
template <int P>
struct Fit {
  Vec d[P];
  Vec cost;  // ||r||^2, +inf when the columns are dependent
  Vec a[P];
  Vec jtj[P][P];
  Vec jtr[P];
  Vec curvature[P];  // T_q (VarProKernel::Curvature in path_polish.cc)
};

template <int P>
TOF_FPK_INLINE void Select(Mask m, const Fit<P>& from, Fit<P>* to) {
  for (int q = 0; q < P; ++q) {
    to->d[q] = m ? from.d[q] : to->d[q];
    to->a[q] = m ? from.a[q] : to->a[q];
    to->jtr[q] = m ? from.jtr[q] : to->jtr[q];
    to->curvature[q] = m ? from.curvature[q] : to->curvature[q];
    for (int s = 0; s < P; ++s) {
      to->jtj[q][s] = m ? from.jtj[q][s] : to->jtj[q][s];
    }
  }
  to->cost = m ? from.cost : to->cost;
}

// Reflectivities are non-negative (path_polish.h).
template <int P>
TOF_FPK_INLINE Mask Physical(const Fit<P>& f) {
  Mask m = f.a[0] >= Splat(0.0);
  for (int q = 1; q < P; ++q) m &= f.a[q] >= Splat(0.0);
  return m;
}

// Cholesky of the symmetric P x P `m` (upper triangle read): lower factor
// in l, reciprocal diagonal in inv, pivots (squared diagonal) in pivot.
template <int P>
TOF_FPK_INLINE void Cholesky(const Vec (&m)[P][P],
                             Vec (&l)[P][P],
                             Vec (&inv)[P],
                             Vec (&pivot)[P]) {
  for (int j = 0; j < P; ++j) {
    Vec d = m[j][j];
    for (int k = 0; k < j; ++k) d -= l[j][k] * l[j][k];
    pivot[j] = d;
    inv[j] = Splat(1.0) / Sqrt(Max(d, Splat(1e-300)));
    for (int i = j + 1; i < P; ++i) {
      Vec s = m[j][i];
      for (int k = 0; k < j; ++k) s -= l[i][k] * l[j][k];
      l[i][j] = s * inv[j];
    }
  }
}

// Solves L L^T x = b in place.
template <int P>
TOF_FPK_INLINE void CholeskySolve(const Vec (&l)[P][P],
                                  const Vec (&inv)[P],
                                  Vec (&b)[P]) {
  for (int i = 0; i < P; ++i) {
    Vec s = b[i];
    for (int k = 0; k < i; ++k) s -= l[i][k] * b[k];
    b[i] = s * inv[i];
  }
  for (int i = P - 1; i >= 0; --i) {
    Vec s = b[i];
    for (int k = i + 1; k < P; ++k) s -= l[k][i] * b[k];
    b[i] = s * inv[i];
  }
}

// The fit at f->d (see the file comment). With r_re/r_im, also writes the
// residual r_i and takes the cost from it (explicit, as the reference).
template <int P, int kN>
__attribute__((noinline)) void Evaluate(const Context<kN>& ctx,
                                        Fit<P>* f,
                                        Mask* bad,
                                        Vec* r_re = nullptr,
                                        Vec* r_im = nullptr) {
  const int n = ctx.Size();
  CVec z[kMaxN][P];
  CVec step[P];
  for (int q = 0; q < P; ++q) {
    Vec s;
    Vec c;
    SinCos(Splat(ctx.base_wavenumber) * f->d[q], &s, &c, bad);
    const CVec w = {c, -s};  // exp(-j k_1 d)
    z[0][q] = Power(w, ctx.first_harmonic);
    step[q] = ctx.harmonic_step == ctx.first_harmonic
                  ? z[0][q]
                  : Power(w, ctx.harmonic_step);
  }
  // Upper triangles (q < r) of G, S1 = sum k Im(conj z_q z_r) and
  // S2 = sum k^2 Re(conj z_q z_r); A^T b = Re sum conj(z_q) X,
  // t_q = sum k Im(conj z_q X) and u_q = sum k^2 Re(conj z_q X).
  Vec gram[P][P];
  Vec s1[P][P];
  Vec s2[P][P];
  Vec atb[P];
  Vec t[P];
  Vec u[P];
  for (int q = 0; q < P; ++q) {
    atb[q] = Splat(0.0);
    t[q] = Splat(0.0);
    u[q] = Splat(0.0);
    for (int r = q + 1; r < P; ++r) {
      gram[q][r] = Splat(0.0);
      s1[q][r] = Splat(0.0);
      s2[q][r] = Splat(0.0);
    }
  }
  // The recurrence runs inside this loop, so its multiplication chains
  // (each step waits on the previous) overlap with the accumulations: two
  // chains per path (even and odd i, stepping by step^2) and two partial
  // sums for A^T b and t, so that a single path is not bound by latency.
  CVec step2[P];
  Vec atb_odd[P];
  Vec t_odd[P];
  for (int q = 0; q < P; ++q) {
    step2[q] = Mul(step[q], step[q]);
    atb_odd[q] = Splat(0.0);
    t_odd[q] = Splat(0.0);
  }
  for (int i = 0; i < n; ++i) {
    const Vec k = Splat(ctx.k[i]);
    const Vec k2 = Splat(ctx.k[i] * ctx.k[i]);
    if (i == 1) {
      for (int q = 0; q < P; ++q) z[1][q] = Mul(z[0][q], step[q]);
    } else if (i > 1) {
      for (int q = 0; q < P; ++q) z[i][q] = Mul(z[i - 2][q], step2[q]);
    }
    Vec* atb_i = i % 2 == 0 ? atb : atb_odd;
    Vec* t_i = i % 2 == 0 ? t : t_odd;
    for (int q = 0; q < P; ++q) {
      const Vec re_zx = z[i][q].re * ctx.x_re[i] + z[i][q].im * ctx.x_im[i];
      atb_i[q] += re_zx;
      u[q] += k2 * re_zx;
      t_i[q] += k * (z[i][q].re * ctx.x_im[i] - z[i][q].im * ctx.x_re[i]);
      for (int r = q + 1; r < P; ++r) {
        const CVec p = ConjMul(z[i][q], z[i][r]);
        gram[q][r] += p.re;
        s1[q][r] += k * p.im;
        s2[q][r] += k2 * p.re;
      }
    }
  }
  for (int q = 0; q < P; ++q) {
    atb[q] += atb_odd[q];
    t[q] += t_odd[q];
    gram[q][q] = Splat(static_cast<double>(n));
    s2[q][q] = Splat(ctx.k2_sum);
    s1[q][q] = Splat(0.0);
    for (int r = q + 1; r < P; ++r) {
      gram[r][q] = gram[q][r];
      s1[r][q] = -s1[q][r];
      s2[r][q] = s2[q][r];
    }
  }
  Vec l[P][P];
  Vec inv[P];
  Vec pivot[P];
  Cholesky<P>(gram, l, inv, pivot);
  // Eigen's LLT fails on a pivot <= 0; the reference then also rejects a
  // pivot below kMinGramReciprocalCondition of the largest.
  Mask dependent = None();
  Vec max_pivot = pivot[0];
  Vec min_pivot = pivot[0];
  for (int q = 0; q < P; ++q) {
    dependent |= ~(pivot[q] > Splat(0.0));
    max_pivot = Max(max_pivot, pivot[q]);
    min_pivot = Min(min_pivot, pivot[q]);
  }
  dependent |= ~(min_pivot > Splat(kMinGramReciprocalCondition) * max_pivot);
  Vec a[P];
  for (int q = 0; q < P; ++q) a[q] = atb[q];
  CholeskySolve<P>(l, inv, a);

  // Without a second pass over the frequencies (r = X - sum_s a_s z_s):
  //   ||r||^2 = ||X||^2 - a^T A^T b            (a solves G a = A^T b),
  //   A^T r = A^T b - G a,
  //   sum_i k_i Im(conj z_iq r_i) = t_q - sum_s a_s S1_qs,
  //   sum_i k_i^2 Re(conj z_iq r_i) = u_q - sum_s a_s S2_qs.
  // The first is exact up to rounding of order eps ||X||^2, far below the
  // noise; the explicit residual is computed where it is an output.
  Vec cost = ctx.norm2;
  Vec atr[P];
  Vec dtr[P];
  for (int q = 0; q < P; ++q) {
    cost -= a[q] * atb[q];
    atr[q] = atb[q];
    dtr[q] = t[q];
    Vec d2tr = u[q];
    for (int s = 0; s < P; ++s) {
      atr[q] -= gram[q][s] * a[s];
      dtr[q] -= s1[q][s] * a[s];
      d2tr -= s2[q][s] * a[s];
    }
    // T_q = sum_i k_i^2 Re(conj(a_q z_iq) r_i) (path_polish.cc).
    f->curvature[q] = a[q] * d2tr;
  }
  cost = Max(cost, Splat(0.0));
  if (r_re != nullptr) {
    cost = Splat(0.0);
    for (int i = 0; i < n; ++i) {
      CVec r = {ctx.x_re[i], ctx.x_im[i]};
      for (int q = 0; q < P; ++q) {
        r.re -= a[q] * z[i][q].re;
        r.im -= a[q] * z[i][q].im;
      }
      cost += r.re * r.re + r.im * r.im;
      r_re[i] = r.re;
      r_im[i] = r.im;
    }
  }
  // C = G^-1 M column by column; J^T J = D^T D - M^T C; J^T r.
  Vec m[P][P];
  for (int q = 0; q < P; ++q) {
    m[q][q] = Splat(0.0);
    for (int r = q + 1; r < P; ++r) {
      m[q][r] = a[r] * s1[q][r];
      m[r][q] = -a[q] * s1[q][r];
    }
  }
  Vec c[P][P];  // c[column][row]
  for (int r = 0; r < P; ++r) {
    for (int s = 0; s < P; ++s) c[r][s] = m[s][r];
    CholeskySolve<P>(l, inv, c[r]);
  }
  for (int q = 0; q < P; ++q) {
    for (int r = q; r < P; ++r) {
      Vec v = a[q] * a[r] * s2[q][r];
      for (int s = 0; s < P; ++s) v -= m[s][q] * c[r][s];
      f->jtj[q][r] = v;
      f->jtj[r][q] = v;
    }
    Vec g = a[q] * dtr[q];
    for (int r = 0; r < P; ++r) g += c[q][r] * atr[r];
    f->jtr[q] = g;
    f->a[q] = a[q];
  }
  f->cost = (dependent | ~Finite(cost)) ? Splat(kInf) : cost;
}

// Levenberg-Marquardt from *best (a fit) on the lanes of `active`, as
// LevenbergMarquardt in path_polish.cc (with its restart probes against
// restart_of, +inf for a first descent); leaves the best fit in *best.
template <int P, int kN>
__attribute__((noinline)) void Descend(const Context<kN>& ctx,
                                       const FastPolishShape& shape,
                                       Fit<P>* best,
                                       Mask active,
                                       Mask* bad,
                                       Vec restart_of = Splat(kInf)) {
  active &= best->cost < Splat(kInf);
  Vec damping = Splat(-1.0);  // set from J^T J on the first iteration
  Vec iterations = Splat(0.0);
  const Vec max_iterations = Splat(static_cast<double>(shape.max_iterations));
  // sigma^2 / (2N - 2P): the residual's cost to the noise variance.
  const Vec noise_scale =
      Splat(shape.depth_tolerance_sigma * shape.depth_tolerance_sigma /
            (2 * ctx.Size() - 2 * P > 1 ? 2 * ctx.Size() - 2 * P : 1));
  Fit<P> trial;
  while (Any(active)) {
    Vec trace = best->jtj[0][0];
    for (int q = 1; q < P; ++q) trace += best->jtj[q][q];
    damping = damping < Splat(0.0)
                  ? Splat(shape.initial_damping) * trace / Splat(double{P})
                  : damping;
    // The damping loop's bound: a lane past it had no accepted step.
    active &= damping <= Splat(kMaxDamping) * (Splat(1.0) + trace);
    // Newton's system J^T J + diag(T) where it is positive definite at
    // this damping, else Gauss-Newton's J^T J (as the reference).
    Vec lhs[P][P];
    for (int q = 0; q < P; ++q) {
      for (int r = 0; r < P; ++r) lhs[q][r] = best->jtj[q][r];
      lhs[q][q] += best->curvature[q] + damping;
    }
    Vec l[P][P];
    Vec inv[P];
    Vec pivot[P];
    Cholesky<P>(lhs, l, inv, pivot);
    Mask indefinite = None();
    for (int q = 0; q < P; ++q) indefinite |= ~(pivot[q] > Splat(0.0));
    if (Any(indefinite & active)) {
      for (int q = 0; q < P; ++q) {
        lhs[q][q] = indefinite ? best->jtj[q][q] + damping : lhs[q][q];
      }
      Cholesky<P>(lhs, l, inv, pivot);
    }
    Vec step[P];
    for (int q = 0; q < P; ++q) step[q] = -best->jtr[q];
    CholeskySolve<P>(l, inv, step);
    // PolishOptions' stopping test (StepConverged in path_polish.cc).
    const Vec noise2 = best->cost * noise_scale;
    Mask converged = Mask{} == Mask{};
    for (int q = 0; q < P; ++q) {
      active &= pivot[q] > Splat(0.0);  // LLT failed: stop
      active &= Finite(step[q]);
      converged &= (Abs(step[q]) < Splat(shape.depth_tolerance_m)) |
                   (step[q] * step[q] * best->jtj[q][q] <= noise2);
    }
    if (!Any(active)) break;
    for (int q = 0; q < P; ++q) {
      trial.d[q] = active ? best->d[q] + step[q] : best->d[q];
    }
    Evaluate<P>(ctx, &trial, bad);
    const Mask accept = active & (trial.cost < best->cost);
    Select<P>(accept, trial, best);
    const Vec rejected_damping =
        damping == Splat(0.0) ? Splat(kDampingFloor) : damping * kDampingFactor;
    damping = accept ? damping / kDampingFactor
                     : (active ? rejected_damping : damping);
    iterations = accept ? iterations + 1.0 : iterations;
    // Converged on a proposed step below the tolerance, taken or not (see
    // LevenbergMarquardt in path_polish.cc).
    active &= ~(converged | (accept & (iterations >= max_iterations)));
    for (int i = 0; i < kFastPolishRestartProbes; ++i) {
      active &=
          ~(accept &
            (iterations ==
             Splat(static_cast<double>(shape.restart_probe_steps[i]))) &
            (best->cost > Splat(shape.restart_abandon_ratio[i]) * restart_of));
    }
  }
}

// The residual periodogram on the reference's grid, Y(v) = sum_i r_i
// exp(+j 2 pi i v / G), v = 0..G-1 (FastPolishShape), into y_re / y_im.
// With G = 4N and N a power of two: v = 4 a + s splits Y into four N-point
// DFTs of r_i exp(+j 2 pi i s / G), each a radix-2 FFT (N/2 log2 N complex
// products instead of N^2); otherwise the direct sum.
template <int kN>
TOF_FPK_INLINE void ResidualSpectrum(const Context<kN>& ctx,
                                     const FastPolishShape& shape,
                                     const Vec* r_re,
                                     const Vec* r_im,
                                     Vec* y_re,
                                     Vec* y_im) {
  const int n = ctx.Size();
  const int grid = shape.grid;
  const double* tw_re = shape.twiddle_re;
  const double* tw_im = shape.twiddle_im;
  if (n < 2 || (n & (n - 1)) != 0 || grid != 4 * n) {
    for (int v = 0; v < grid; ++v) {
      int u = 0;
      Vec re = Splat(0.0);
      Vec im = Splat(0.0);
      for (int i = 0; i < n; ++i) {
        const Vec c = Splat(tw_re[u]);
        const Vec s = Splat(tw_im[u]);
        // (r_re + j r_im) (c + j s)
        re += r_re[i] * c - r_im[i] * s;
        im += r_re[i] * s + r_im[i] * c;
        u += v;
        if (u >= grid) u -= grid;
      }
      y_re[v] = re;
      y_im[v] = im;
    }
    return;
  }
  int bits = 0;
  while ((1 << bits) < n) ++bits;
  for (int s = 0; s < 4; ++s) {
    // Bit-reversed load of r_i exp(+j 2 pi i s / G) (s = 0: r itself).
    Vec a_re[kMaxN];
    Vec a_im[kMaxN];
    for (int i = 0; i < n; ++i) {
      int reversed = 0;
      for (int b = 0; b < bits; ++b)
        reversed |= ((i >> b) & 1) << (bits - 1 - b);
      if (s == 0) {
        a_re[reversed] = r_re[i];
        a_im[reversed] = r_im[i];
        continue;
      }
      const int u = i * s;  // < G
      const Vec c = Splat(tw_re[u]);
      const Vec t = Splat(tw_im[u]);
      a_re[reversed] = r_re[i] * c - r_im[i] * t;
      a_im[reversed] = r_re[i] * t + r_im[i] * c;
    }
    // Decimation in time; exp(+j 2 pi k / len) = twiddle[k G / len]. The
    // k = 0 butterflies multiply by exactly 1, so they only add.
    for (int len = 2; len <= n; len <<= 1) {
      const int half = len >> 1;
      const int stride = grid / len;
      for (int first = 0; first < n; first += len) {
        {
          const int hi = first + half;
          const Vec p_re = a_re[hi];
          const Vec p_im = a_im[hi];
          a_re[hi] = a_re[first] - p_re;
          a_im[hi] = a_im[first] - p_im;
          a_re[first] += p_re;
          a_im[first] += p_im;
        }
        for (int k = 1; k < half; ++k) {
          const Vec c = Splat(tw_re[k * stride]);
          const Vec t = Splat(tw_im[k * stride]);
          const int lo = first + k;
          const int hi = lo + half;
          const Vec p_re = a_re[hi] * c - a_im[hi] * t;
          const Vec p_im = a_re[hi] * t + a_im[hi] * c;
          a_re[hi] = a_re[lo] - p_re;
          a_im[hi] = a_im[lo] - p_im;
          a_re[lo] += p_re;
          a_im[lo] += p_im;
        }
      }
    }
    for (int a = 0; a < n; ++a) {
      y_re[4 * a + s] = a_re[a];
      y_im[4 * a + s] = a_im[a];
    }
  }
}

// Depth of the strongest peak of the residual's periodogram on the
// reference's grid (first maximum in grid order, as the reference); its
// power |sum_i r_i exp(+j w_i t)|^2 in *peak_power. Grid point g is
// spectrum bin (m g) mod G (FastPolishShape).
template <int kN>
TOF_FPK_INLINE Vec PeakDepth(const Context<kN>& ctx,
                             const FastPolishShape& shape,
                             const Vec* r_re,
                             const Vec* r_im,
                             Vec* peak_power) {
  const int grid = shape.grid;
  Vec y_re[4 * kMaxN];
  Vec y_im[4 * kMaxN];
  ResidualSpectrum(ctx, shape, r_re, r_im, y_re, y_im);
  // Four running maxima, over g = 4 j + c, so that their compare-and-select
  // chains overlap; merged so that the first maximum in grid order wins, as
  // with one. v = m g mod G steps without a division.
  constexpr int kChains = 4;
  Vec chain_power[kChains];
  Vec chain_g[kChains];
  for (int c = 0; c < kChains; ++c) {
    chain_power[c] = Splat(-1.0);
    chain_g[c] = Splat(0.0);
  }
  const int stride = shape.grid_stride % grid;
  int v = 0;
  for (int g0 = 0; g0 < grid; g0 += kChains) {
    for (int c = 0; c < kChains && g0 + c < grid; ++c) {
      const Vec power = y_re[v] * y_re[v] + y_im[v] * y_im[v];
      const Mask better = power > chain_power[c];
      chain_power[c] = better ? power : chain_power[c];
      chain_g[c] = better ? Splat(static_cast<double>(g0 + c)) : chain_g[c];
      v += stride;
      if (v >= grid) v -= grid;
    }
  }
  Vec best_power = chain_power[0];
  Vec best_g = chain_g[0];
  for (int c = 1; c < kChains; ++c) {
    const Mask better =
        (chain_power[c] > best_power) |
        ((chain_power[c] == best_power) & (chain_g[c] < best_g));
    best_power = better ? chain_power[c] : best_power;
    best_g = better ? chain_g[c] : best_g;
  }
  *peak_power = best_power;
  return Splat(shape.range_m) * best_g / Splat(static_cast<double>(grid));
}

// The coefficients of the batch and ||X||^2.
template <int kN>
TOF_FPK_INLINE void LoadContext(const FastPolishShape& shape,
                                const FastPolishBatch& batch,
                                int lane0,
                                Context<kN>* ctx) {
  ctx->n = shape.coefficients;
  ctx->first_harmonic = shape.first_harmonic;
  ctx->harmonic_step = shape.harmonic_step;
  ctx->base_wavenumber = shape.base_wavenumber;
  Vec norm2 = Splat(0.0);
  const int n = ctx->Size();
  for (int i = 0; i < n; ++i) {
    ctx->k[i] = shape.base_wavenumber *
                (shape.first_harmonic + i * shape.harmonic_step);
    ctx->k2_sum += ctx->k[i] * ctx->k[i];
    ctx->x_re[i] = Load(batch.x_re[i] + lane0);
    ctx->x_im[i] = Load(batch.x_im[i] + lane0);
    norm2 += ctx->x_re[i] * ctx->x_re[i] + ctx->x_im[i] * ctx->x_im[i];
  }
  ctx->norm2 = norm2;
}

// The explicit residual at best's depths and the restart gate on its
// periodogram: the lanes of `going` whose peak is coherent enough
// (PolishOptions::restart_coherence; 0 lets every lane through), with
// the peak's depth in *peak and the explicit ||r||^2 in *residual_cost.
template <int P, int kN>
TOF_FPK_INLINE Mask RestartGate(const Context<kN>& ctx,
                                const FastPolishShape& shape,
                                const Fit<P>& best,
                                Mask going,
                                Vec* peak,
                                Vec* residual_cost,
                                Mask* bad) {
  Vec r_re[kMaxN];
  Vec r_im[kMaxN];
  Fit<P> at_best = best;
  Evaluate<P>(ctx, &at_best, bad, r_re, r_im);  // cost = ||r||^2
  *residual_cost = at_best.cost;
  Vec peak_power;
  *peak = PeakDepth(ctx, shape, r_re, r_im, &peak_power);
  if (shape.restart_significance > 0.0) {
    going &= peak_power > Splat(shape.restart_significance) * at_best.cost;
  }
  return going;
}

// One restart round on the lanes of `going` (path_polish.cc): each path in
// turn moved to `peak` and descended again; the best physical fit replaces
// *best where it lowers *cost. Returns the lanes it improved.
template <int P, int kN>
TOF_FPK_INLINE Mask RestartRound(const Context<kN>& ctx,
                                 const FastPolishShape& shape,
                                 Vec peak,
                                 Mask going,
                                 Fit<P>* best,
                                 Vec* cost,
                                 Mask* bad) {
  Fit<P> best_round = *best;
  Vec cost_round = *cost;
  for (int q = 0; q < P; ++q) {
    Fit<P> trial = *best;
    trial.d[q] = going ? peak : trial.d[q];
    Evaluate<P>(ctx, &trial, bad);
    const Mask started = going & (trial.cost < Splat(kInf));
    Descend<P>(ctx, shape, &trial, started, bad, *cost);
    const Mask better =
        started & Physical<P>(trial) & (trial.cost < cost_round);
    Select<P>(better, trial, &best_round);
    cost_round = better ? trial.cost : cost_round;
  }
  const Mask improved = going & (cost_round < *cost);
  Select<P>(improved, best_round, best);
  *cost = improved ? cost_round : *cost;
  return improved;
}

// Writes a lane's answer: the outcome (-1 where `bad`, 2 where `pending`,
// else 1 where replaced, 0 where the start is kept), best's depths and
// amplitudes and the relative residual sqrt(residual_cost) / ||X||.
template <int P, int kN>
TOF_FPK_INLINE void StoreAnswer(const Context<kN>& ctx,
                                const Fit<P>& best,
                                Vec residual_cost,
                                Mask replaced,
                                Mask pending,
                                Mask bad,
                                int lane0,
                                FastPolishBatch* batch) {
  const Vec kept_or_replaced = replaced ? Splat(1.0) : Splat(0.0);
  const Vec outcome =
      bad ? Splat(-1.0) : (pending ? Splat(2.0) : kept_or_replaced);
  Store(batch->outcome + lane0, outcome);
  for (int q = 0; q < P; ++q) {
    Store(batch->depth[q] + lane0, best.d[q]);
    Store(batch->amplitude[q] + lane0, Abs(best.a[q]));
  }
  Store(batch->residual + lane0,
        Sqrt(residual_cost) / Max(Sqrt(ctx.norm2), Splat(1e-300)));
}

// The restart rounds on the lanes of `going`, the first with `peak` (its
// gate already passed in the kDescend stage); later rounds gate again.
template <int P, int kN>
TOF_FPK_INLINE void RestartRounds(const Context<kN>& ctx,
                                  const FastPolishShape& shape,
                                  Vec peak,
                                  Mask going,
                                  Fit<P>* best,
                                  Vec* cost,
                                  Mask* bad) {
  for (int round = 0; round < shape.residual_restarts && Any(going); ++round) {
    if (round > 0) {
      Vec unused_cost;
      going =
          RestartGate<P>(ctx, shape, *best, going, &peak, &unused_cost, bad);
      if (!Any(going)) break;
    }
    going = RestartRound<P>(ctx, shape, peak, going, best, cost, bad);
  }
}

// FastPolishStage::kDescend.
template <int P, int kN>
void DescendStage(const FastPolishShape& shape,
                  int lane0,
                  FastPolishBatch* batch) {
  Context<kN> ctx;
  LoadContext(shape, *batch, lane0, &ctx);
  Mask bad = None();

  Fit<P> start;
  for (int q = 0; q < P; ++q) start.d[q] = Load(batch->depth[q] + lane0);
  Evaluate<P>(ctx, &start, &bad);
  // No signal, or a degenerate start: keep the start.
  const Mask valid = (ctx.norm2 > Splat(0.0)) & (start.cost < Splat(kInf));

  Fit<P> best = start;
  Descend<P>(ctx, shape, &best, valid, &bad);
  const Vec cost = Physical<P>(best) ? best.cost : Splat(kInf);
  Store(batch->start_cost + lane0, start.cost);

  // The output residual comes from the explicit fit at the best depths (as
  // the reference's refit); the restart gate computes it anyway.
  Vec residual_cost;
  Mask pending = None();
  if (shape.residual_restarts > 0) {
    Vec peak;
    pending =
        RestartGate<P>(ctx, shape, best, valid, &peak, &residual_cost, &bad);
    Store(batch->peak_depth + lane0, peak);
  } else {
    Vec r_re[kMaxN];
    Vec r_im[kMaxN];
    Fit<P> final_fit = best;
    Evaluate<P>(ctx, &final_fit, &bad, r_re, r_im);
    residual_cost = final_fit.cost;
  }
  StoreAnswer<P>(ctx,
                 best,
                 residual_cost,
                 valid & (cost < start.cost),
                 pending,
                 bad,
                 lane0,
                 batch);
}

// FastPolishStage::kRestarts: every lane is a pending one.
template <int P, int kN>
void RestartStage(const FastPolishShape& shape,
                  int lane0,
                  FastPolishBatch* batch) {
  Context<kN> ctx;
  LoadContext(shape, *batch, lane0, &ctx);
  Mask bad = None();

  // The kDescend call's best fit, recomputed from its depths (the same
  // arithmetic, so the same fit bit for bit).
  Fit<P> best;
  for (int q = 0; q < P; ++q) best.d[q] = Load(batch->depth[q] + lane0);
  Evaluate<P>(ctx, &best, &bad);
  Vec cost = Physical<P>(best) ? best.cost : Splat(kInf);
  const Vec start_cost = Load(batch->start_cost + lane0);
  const Mask all = Mask{} == Mask{};
  RestartRounds<P>(
      ctx, shape, Load(batch->peak_depth + lane0), all, &best, &cost, &bad);

  Vec r_re[kMaxN];
  Vec r_im[kMaxN];
  Fit<P> final_fit = best;
  Evaluate<P>(ctx, &final_fit, &bad, r_re, r_im);
  StoreAnswer<P>(
      ctx, best, final_fit.cost, cost < start_cost, None(), bad, lane0, batch);
}

template <int P, int kN>
void SolveStage(const FastPolishShape& shape,
                int lane0,
                FastPolishBatch* batch) {
  if (shape.stage == FastPolishStage::kDescend) {
    DescendStage<P, kN>(shape, lane0, batch);
  } else {
    RestartStage<P, kN>(shape, lane0, batch);
  }
}

// The sensor's plan (N = 16 coefficients) gets its own compiled instance;
// any other N runs the generic one. One slice of W lanes at a time.
template <int P>
void Solve(const FastPolishShape& shape, FastPolishBatch* batch) {
  for (int lane0 = 0; lane0 < kFastPolishLanes; lane0 += W) {
    if (shape.coefficients == 16) {
      SolveStage<P, 16>(shape, lane0, batch);
    } else {
      SolveStage<P, 0>(shape, lane0, batch);
    }
  }
}

}  // namespace
}  // namespace TOF_FAST_POLISH_NAMESPACE

void TOF_FAST_POLISH_ENTRY(const FastPolishShape& shape,
                           FastPolishBatch* batch) {
  switch (shape.paths) {
    case 1:
      TOF_FAST_POLISH_NAMESPACE::Solve<1>(shape, batch);
      break;
    case 2:
      TOF_FAST_POLISH_NAMESPACE::Solve<2>(shape, batch);
      break;
    case 3:
      TOF_FAST_POLISH_NAMESPACE::Solve<3>(shape, batch);
      break;
    default:
      for (int lane = 0; lane < kFastPolishLanes; ++lane) {
        batch->outcome[lane] = -1;
      }
      break;
  }
}

}  // namespace tof::internal
