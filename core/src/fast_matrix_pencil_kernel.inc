// The fast forward-backward matrix pencil, kFastMpLanes pixels at a time.
// Included by fast_matrix_pencil_kernel_<isa>.cc, which defines
// TOF_FAST_MP_NAMESPACE (a namespace unique to the instruction set),
// TOF_FAST_MP_ENTRY (the entry point declared in fast_matrix_pencil_kernel.h)
// and TOF_FAST_MP_VECTOR_LANES (doubles per vector register).
// Uses GCC/Clang vector extensions only: no Eigen, no std templates, so the
// code compiled with wide-ISA flags cannot be shared with other translation
// units through inline-function merging.
//
// Method, per pixel (y_i, i = 0..N-1; L the pencil parameter; n = L + 1):
//  1. The forward-backward Hankel Z = [H; Pi conj(H) Pi] (H(r, c) = y_{r+c})
//     is centro-Hermitian, so with the sparse unitary Q_n of the unitary
//     matrix pencil, Q^H Z^H Z Q = 2 Re((H Q)^H (H Q)) =: 2 S is real
//     symmetric n x n. S costs one real rank-2 update per Hankel row.
//  2. The rank-P dominant subspace E of S by orthogonal (subspace) iteration
//     from a fixed start; converged when the Rayleigh-Ritz residual
//     ||S E - E B||_F is below 1e-3 of the mean non-signal eigenvalue (or
//     1e-13 of trace S). V = Q E spans the same subspace as the reference's
//     top-P right singular vectors of Z. Lanes not converged after
//     kFastMpMaxSubspaceIterations are returned unconverged with their
//     iterate; the caller gathers them into full batches that resume the
//     iteration (shape.resume) or run the exact cyclic Jacobi on S
//     (shape.exact). With the path count on, lanes whose iterate proves that
//     they have fewer than P paths stop early (count_bound).
//  3. V is conjugate-centro (V_{n-1-i} = conj V_i), so the shift-invariance
//     least-squares Phi = (V1^H V1)^-1 V1^H V2 needs half the products and
//     V1^H V1 = I - w w^H is inverted in closed form (Sherman-Morrison).
//  4. Eigenvalues of the P x P Phi: P = 1 direct, P = 2 quadratic formula,
//     P = 3 Durand-Kerner iteration on the characteristic cubic.
//  5. Amplitudes: the P x P normal equations of the unit-modulus Vandermonde
//     system (Cholesky), then the residual from the explicit fit.
// Any lane whose step fails a check is marked unsolved for the reference.

#include <cstring>

#include "fast_matrix_pencil_kernel.h"

namespace tof::internal {
namespace TOF_FAST_MP_NAMESPACE {
namespace {

#define TOF_FMP_INLINE inline __attribute__((always_inline))

// Lanes per vector: the width of the instruction set's registers
// (TOF_FAST_MP_VECTOR_LANES doubles, set by the including file). A batch of
// kFastMpLanes pixels is solved as kFastMpLanes / W slices of W lanes each:
// GCC 12 lowers generic vectors wider than the registers to memory round
// trips and scalar masks, which made an 8-lane AVX2 build slower than SSE2.
constexpr int W = TOF_FAST_MP_VECTOR_LANES;
static_assert(kFastMpLanes % W == 0, "a batch is a whole number of slices");
constexpr int kMaxN = kFastMpMaxCoefficients;
constexpr int kMaxP = kFastMpMaxPaths;

typedef double Vec __attribute__((vector_size(W * sizeof(double))));
typedef long long Mask __attribute__((vector_size(W * sizeof(long long))));

// Convergence and degeneracy thresholds (dimensionless, see the header).
constexpr double kSubspaceKappa = 1e-3;   // residual vs noise eigenvalue
constexpr double kSubspaceFloor = 1e-13;  // residual vs trace S
constexpr int kMaxJacobiSweeps = 12;
constexpr double kJacobiTolerance = 1e-10;       // off-diagonal vs ||S||
constexpr double kRankFloor = 1e-9;              // basis norm vs trace S
constexpr double kMinPencilDenominator = 1e-10;  // 1 - ||w||^2
constexpr int kMaxRootIterations = 60;
constexpr double kRootStep2 = 1e-28;    // |dz|^2 to stop (|z| ~ 1)
constexpr double kRootAccept2 = 1e-22;  // |dz|^2 accepted as converged
constexpr double kMinRootModulus2 = 1e-20;
constexpr double kMinCholeskyPivot = 1e-8;  // pivot^2 / N: distinct paths
constexpr double kInvSqrt2 = 0.70710678118654752440;

// s in every lane, as a bare broadcast: s - 0 is s for every s, so the
// subtraction folds away. (Vec{} + s would keep an add, since
// -0.0 + 0.0 = +0.0.)
TOF_FMP_INLINE Vec Splat(double s) { return s - Vec{}; }
TOF_FMP_INLINE Vec Load(const double* p) {
  Vec v;
  std::memcpy(&v, p, sizeof(Vec));
  return v;
}
TOF_FMP_INLINE void Store(double* p, Vec v) { std::memcpy(p, &v, sizeof(Vec)); }
TOF_FMP_INLINE Vec Sqrt(Vec v) {
  Vec r;
  for (int i = 0; i < W; ++i) r[i] = __builtin_sqrt(v[i]);
  return r;
}
TOF_FMP_INLINE Vec Max(Vec a, Vec b) { return a > b ? a : b; }
TOF_FMP_INLINE bool All(Mask m) {
  long long acc = -1;
  for (int i = 0; i < W; ++i) acc &= m[i];
  return acc != 0;
}
// All-ones where v is finite (NaN and Inf give v - v != 0).
TOF_FMP_INLINE Mask Finite(Vec v) { return (v - v) == Splat(0.0); }

struct CVec {
  Vec re;
  Vec im;
};
TOF_FMP_INLINE CVec Add(CVec a, CVec b) { return {a.re + b.re, a.im + b.im}; }
TOF_FMP_INLINE CVec Sub(CVec a, CVec b) { return {a.re - b.re, a.im - b.im}; }
TOF_FMP_INLINE CVec Mul(CVec a, CVec b) {
  return {a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re};
}
// conj(a) * b
TOF_FMP_INLINE CVec ConjMul(CVec a, CVec b) {
  return {a.re * b.re + a.im * b.im, a.re * b.im - a.im * b.re};
}
TOF_FMP_INLINE CVec Conj(CVec a) { return {a.re, -a.im}; }
TOF_FMP_INLINE CVec Scale(CVec a, Vec s) { return {a.re * s, a.im * s}; }
TOF_FMP_INLINE Vec Abs2(CVec a) { return a.re * a.re + a.im * a.im; }

// atan2(y, x) in [-pi, pi], within a few ulp of std::atan2 (tested against
// it). The ratio t = min(|x|, |y|) / max(|x|, |y|) in [0, 1] goes through
// the Cephes arctangent (Moshier): atan t = t + t^3 R(t^2) with a degree
// 4/5 rational R on [0, 0.66], and atan t = pi/4 + atan((t - 1) / (t + 1))
// above 0.66; then the octant: pi/2 - a where |y| > |x|, pi - a where
// x < 0, the sign of y. atan2(0, 0) = 0 (as std::atan2 for +0).
TOF_FMP_INLINE Vec Atan2(Vec y, Vec x) {
  constexpr double kP0 = -8.750608600031904122785e-1;
  constexpr double kP1 = -1.615753718733365076637e1;
  constexpr double kP2 = -7.500855792314704667340e1;
  constexpr double kP3 = -1.228866684490136173410e2;
  constexpr double kP4 = -6.485021904942025371773e1;
  constexpr double kQ0 = 2.485846490142306297962e1;
  constexpr double kQ1 = 1.650270098316988542046e2;
  constexpr double kQ2 = 4.328810604912902668951e2;
  constexpr double kQ3 = 4.853903996359136964868e2;
  constexpr double kQ4 = 1.945506571482613964425e2;
  constexpr double kPiOver4 = 7.85398163397448309616e-1;
  constexpr double kPiOver2 = 1.57079632679489661923;
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kMoreBits = 6.123233995736765886130e-17;  // pi/4 - kPiOver4
  const Vec ax = x < Splat(0.0) ? -x : x;
  const Vec ay = y < Splat(0.0) ? -y : y;
  const Mask steep = ay > ax;
  const Vec num = steep ? ax : ay;
  const Vec den = steep ? ay : ax;
  const Vec t = den > Splat(0.0) ? num / den : Splat(0.0);
  const Mask upper = t > Splat(0.66);
  const Vec r = upper ? (t - Splat(1.0)) / (t + Splat(1.0)) : t;
  const Vec z = r * r;
  const Vec p =
      (((Splat(kP0) * z + Splat(kP1)) * z + Splat(kP2)) * z + Splat(kP3)) * z +
      Splat(kP4);
  const Vec q = ((((z + Splat(kQ0)) * z + Splat(kQ1)) * z + Splat(kQ2)) * z +
                 Splat(kQ3)) *
                    z +
                Splat(kQ4);
  Vec a = r + r * (z * p / q);
  a = upper ? (Splat(kPiOver4) + (a + Splat(0.5 * kMoreBits))) : a;
  a = steep ? Splat(kPiOver2) - a + Splat(kMoreBits) : a;
  a = x < Splat(0.0) ? Splat(kPi) - a + Splat(2.0 * kMoreBits) : a;
  return y < Splat(0.0) ? -a : a;
}
TOF_FMP_INLINE CVec Div(CVec a, CVec b) {
  const Vec inv = Splat(1.0) / Abs2(b);
  return Scale(ConjMul(b, a), inv);
}
TOF_FMP_INLINE CVec Zero() { return {Splat(0.0), Splat(0.0)}; }
TOF_FMP_INLINE CVec Real(Vec v) { return {v, Splat(0.0)}; }
TOF_FMP_INLINE CVec Sqrt(CVec d) {
  const Vec r = Sqrt(Abs2(d));
  const Vec half = Splat(0.5);
  const Vec re = Sqrt(Max((r + d.re) * half, Splat(0.0)));
  const Vec im = Sqrt(Max((r - d.re) * half, Splat(0.0)));
  return {re, d.im < Splat(0.0) ? -im : im};
}

// A fixed, generic start basis for the subspace iteration (any full-rank
// matrix works; a hash keeps it free of structure aligned with the data).
constexpr double StartEntry(int row, int column) {
  unsigned h = static_cast<unsigned>(row * 7919 + column * 104729 + 12345);
  h *= 2654435761u;
  h ^= h >> 15;
  h *= 2246822519u;
  h ^= h >> 13;
  return static_cast<double>(h) / 2147483648.0 - 1.0;
}
// The start basis tabulated at compile time (the hash cost about a dozen
// instructions per entry when a loop evaluated it at run time).
struct StartBasis {
  double entry[kMaxP][kMaxN];
};
constexpr StartBasis MakeStartBasis() {
  StartBasis b{};
  for (int k = 0; k < kMaxP; ++k) {
    for (int i = 0; i < kMaxN; ++i) b.entry[k][i] = StartEntry(i, k);
  }
  return b;
}
constexpr StartBasis kStartBasis = MakeStartBasis();

// sum_i a_i b_i as three interleaved partial sums: Gram-Schmidt's dot
// products are a serial chain (each column waits for the previous one's
// norm), so their latency, not their flops, sets its speed.
TOF_FMP_INLINE Vec Dot(int n, const Vec* a, const Vec* b) {
  Vec s0 = Splat(0.0);
  Vec s1 = Splat(0.0);
  Vec s2 = Splat(0.0);
  int i = 0;
  for (; i + 3 <= n; i += 3) {
    s0 += a[i] * b[i];
    s1 += a[i + 1] * b[i + 1];
    s2 += a[i + 2] * b[i + 2];
  }
  for (; i < n; ++i) s0 += a[i] * b[i];
  return (s0 + s1) + s2;
}

// Modified Gram-Schmidt of the P columns y into x (y is overwritten with
// the orthogonal, unnormalised columns q_k); flags lanes whose columns are
// (numerically) dependent. The projections use the unnormalised q_j,
// r = (q_j . y_k) / (q_j . q_j), so the chain from one column to the next
// holds a dot product and a division but no square root; the columns are
// normalised at the end, independently of each other.
template <int P>
TOF_FMP_INLINE void Orthonormalize(int n,
                                   Vec (&y)[kMaxP][kMaxN],
                                   Vec rank_floor2,
                                   Vec (&x)[kMaxP][kMaxN],
                                   Mask* degenerate) {
  Vec norm2[kMaxP];
  for (int k = 0; k < P; ++k) {
    for (int j = 0; j < k; ++j) {
      const Vec r = Dot(n, y[j], y[k]) / norm2[j];
      for (int i = 0; i < n; ++i) y[k][i] -= r * y[j][i];
    }
    norm2[k] = Dot(n, y[k], y[k]);
    *degenerate |= ~(norm2[k] > rank_floor2);
    norm2[k] = Max(norm2[k], Splat(1e-300));
  }
  for (int k = 0; k < P; ++k) {
    const Vec inv = Splat(1.0) / Sqrt(norm2[k]);
    for (int i = 0; i < n; ++i) x[k][i] = y[k][i] * inv;
  }
}

// Cyclic Jacobi on the symmetric n x n `a` (destroyed): writes the
// eigenvectors of the P largest eigenvalues, in decreasing order, into `top`.
template <int P>
void JacobiTopEigenvectors(int n,
                           Vec* a,
                           Vec (&top)[kMaxP][kMaxN],
                           Vec (&top_values)[kMaxP]) {
  Vec v[kMaxN * kMaxN];
  for (int i = 0; i < n * n; ++i) v[i] = Splat(0.0);
  Vec scale = Splat(0.0);
  for (int i = 0; i < n; ++i) {
    v[i * n + i] = Splat(1.0);
    for (int j = 0; j < n; ++j) scale += a[i * n + j] * a[i * n + j];
  }
  const Vec tolerance2 = Splat(kJacobiTolerance * kJacobiTolerance) * scale;
  const Vec tiny = Splat(1e-300);
  const int even = n + (n % 2);
  const int rounds = even - 1;
  for (int sweep = 0; sweep < kMaxJacobiSweeps; ++sweep) {
    Vec off = Splat(0.0);
    for (int p = 0; p < n; ++p) {
      for (int q = p + 1; q < n; ++q) off += a[p * n + q] * a[p * n + q];
    }
    if (All(off <= tolerance2)) break;
    // Round-robin (parallel) ordering: each round rotates disjoint pairs,
    // whose rotation parameters are independent, so their divide/sqrt
    // chains overlap instead of running back to back.
    for (int round = 0; round < rounds; ++round) {
      int pair_p[kMaxN];
      int pair_q[kMaxN];
      int pairs = 0;
      for (int i = 0; i < even / 2; ++i) {
        // Circle method: slot 0 fixed, the others rotate.
        const int a_slot = i;
        const int b_slot = even - 1 - i;
        const int pa = a_slot == 0 ? 0 : 1 + (a_slot - 1 + round) % (even - 1);
        const int pb = b_slot == 0 ? 0 : 1 + (b_slot - 1 + round) % (even - 1);
        if (pa >= n || pb >= n) continue;  // the dummy index of an odd n
        pair_p[pairs] = pa < pb ? pa : pb;
        pair_q[pairs] = pa < pb ? pb : pa;
        ++pairs;
      }
      Vec rot_t[kMaxN];
      Vec rot_s[kMaxN];
      Vec rot_tau[kMaxN];
      for (int k = 0; k < pairs; ++k) {
        const int p = pair_p[k];
        const int q = pair_q[k];
        const Vec apq = a[p * n + q];
        const Mask rotate = (apq * apq) > tiny;
        const Vec safe_apq = rotate ? apq : Splat(1.0);
        const Vec theta =
            (a[q * n + q] - a[p * n + p]) / (Splat(2.0) * safe_apq);
        const Vec abs_theta = theta < Splat(0.0) ? -theta : theta;
        Vec t = Splat(1.0) / (abs_theta + Sqrt(theta * theta + Splat(1.0)));
        t = theta < Splat(0.0) ? -t : t;
        t = rotate ? t : Splat(0.0);
        const Vec c = Splat(1.0) / Sqrt(t * t + Splat(1.0));
        rot_t[k] = t;
        rot_s[k] = t * c;
        rot_tau[k] = rot_s[k] / (Splat(1.0) + c);
      }
      for (int k = 0; k < pairs; ++k) {
        const int p = pair_p[k];
        const int q = pair_q[k];
        const Vec t = rot_t[k];
        const Vec s = rot_s[k];
        const Vec tau = rot_tau[k];
        const Vec apq = a[p * n + q];
        a[p * n + p] -= t * apq;
        a[q * n + q] += t * apq;
        a[p * n + q] = Splat(0.0);
        a[q * n + p] = Splat(0.0);
        for (int r = 0; r < n; ++r) {
          if (r == p || r == q) continue;
          const Vec g = a[r * n + p];
          const Vec h = a[r * n + q];
          const Vec gp = g - s * (h + g * tau);
          const Vec hq = h + s * (g - h * tau);
          a[r * n + p] = gp;
          a[p * n + r] = gp;
          a[r * n + q] = hq;
          a[q * n + r] = hq;
        }
        for (int r = 0; r < n; ++r) {
          const Vec g = v[r * n + p];
          const Vec h = v[r * n + q];
          v[r * n + p] = g - s * (h + g * tau);
          v[r * n + q] = h + s * (g - h * tau);
        }
      }
    }
  }
  // Select the P largest eigenvalues lane by lane.
  Mask taken[kMaxN];
  for (int j = 0; j < n; ++j) taken[j] = Mask{} != Mask{};
  for (int k = 0; k < P; ++k) {
    Vec best = Splat(-1e308);
    Vec best_index = Splat(-1.0);
    for (int j = 0; j < n; ++j) {
      const Mask better = (a[j * n + j] > best) & ~taken[j];
      best = better ? a[j * n + j] : best;
      best_index = better ? Splat(static_cast<double>(j)) : best_index;
    }
    for (int i = 0; i < n; ++i) top[k][i] = Splat(0.0);
    top_values[k] = best;
    for (int j = 0; j < n; ++j) {
      const Mask pick = best_index == Splat(static_cast<double>(j));
      taken[j] |= pick;
      for (int i = 0; i < n; ++i) top[k][i] = pick ? v[i * n + j] : top[k][i];
    }
  }
}

// kN, kL > 0: the shape's N and L fixed at compile time (the loops unroll
// and the iterate stays in registers); 0: read from the shape.
template <int P, int kN = 0, int kL = 0>
void Solve(const FastMpShape& shape, int lane0, FastMpBatch* batch) {
  const int N = kN > 0 ? kN : shape.coefficients;
  const int L = kN > 0 ? kL : shape.pencil;
  const int M = N - L;  // forward Hankel rows
  const int n = L + 1;  // Hankel columns
  const int m = n / 2;
  const bool odd = (n % 2) != 0;
  const int mp = odd ? m + 1 : m;  // first column of the sine half of Q
  const Vec s2 = Splat(kInvSqrt2);

  CVec y[kMaxN];
  for (int i = 0; i < N; ++i) {
    y[i] = {Load(batch->y_re[i] + lane0), Load(batch->y_im[i] + lane0)};
  }
  if (shape.transform_re != nullptr) {
    // y <- T y (e.g. self-compensation), N^2 complex multiply-adds per lane.
    CVec t[kMaxN];
    for (int i = 0; i < N; ++i) {
      CVec acc = Zero();
      for (int j = 0; j < N; ++j) {
        const CVec c = {Splat(shape.transform_re[i * N + j]),
                        Splat(shape.transform_im[i * N + j])};
        acc = Add(acc, Mul(c, y[j]));
      }
      t[i] = acc;
    }
    for (int i = 0; i < N; ++i) {
      y[i] = t[i];
      Store(batch->y_re[i] + lane0, y[i].re);
      Store(batch->y_im[i] + lane0, y[i].im);
    }
  }
  Vec y2 = Splat(0.0);
  for (int i = 0; i < N; ++i) y2 += Abs2(y[i]);

  // 1. S = Re((H Q)^H (H Q)), row by row of G = H Q (or as an earlier call
  //    on these coefficients kept it).
  Vec S[kMaxN * kMaxN];
  if (shape.reuse_gram) {
    int entry = 0;
    for (int i = 0; i < n; ++i) {
      for (int j = i; j < n; ++j) {
        S[i * n + j] = Load(batch->gram[entry++] + lane0);
      }
    }
  }
  // Upper triangle only (the lower one is mirrored below); the first row of
  // G initialises it (M >= 1), so S needs no zeroing.
  for (int r = 0; !shape.reuse_gram && r < M; ++r) {
    Vec gr[kMaxN];
    Vec gi[kMaxN];
    for (int c = 0; c < m; ++c) {
      const CVec a = y[r + c];
      const CVec b = y[r + n - 1 - c];
      gr[c] = (a.re + b.re) * s2;
      gi[c] = (a.im + b.im) * s2;
      gr[mp + c] = (b.im - a.im) * s2;  // j (a - b) / sqrt 2
      gi[mp + c] = (a.re - b.re) * s2;
    }
    if (odd) {
      gr[m] = y[r + m].re;
      gi[m] = y[r + m].im;
    }
    for (int i = 0; i < n; ++i) {
      const Vec ri = gr[i];
      const Vec ii = gi[i];
      Vec* row = S + i * n;
      for (int j = i; j < n; ++j) {
        const Vec term = ri * gr[j] + ii * gi[j];
        row[j] = r == 0 ? term : row[j] + term;
      }
    }
  }
  // S and the iterate stay in the batch for a re-solve with fewer paths
  // (FastMpShape::reuse_gram).
  const bool kept = FastMpKeepsGram(shape);
  if (kept && !shape.reuse_gram) {
    int entry = 0;
    for (int i = 0; i < n; ++i) {
      for (int j = i; j < n; ++j) {
        Store(batch->gram[entry++] + lane0, S[i * n + j]);
      }
    }
  }
  Vec trace = Splat(0.0);
  for (int i = 0; i < n; ++i) {
    trace += S[i * n + i];
    for (int j = 0; j < i; ++j) S[i * n + j] = S[j * n + i];
  }

  Mask degenerate = ~(trace > Splat(0.0)) | ~Finite(trace);
  const Vec rank_floor2 = Splat(kRankFloor * kRankFloor) * trace * trace;

  // 2. Subspace iteration.
  Vec x[kMaxP][kMaxN];
  Vec yk[kMaxP][kMaxN];
  for (int k = 0; k < P; ++k) {
    for (int i = 0; i < n; ++i) {
      x[k][i] = shape.resume || shape.reuse_gram
                    ? Load(batch->basis[k][i] + lane0)
                    : Splat(kStartBasis.entry[k][i]);
    }
  }
  const int max_iterations =
      shape.resume ? kFastMpMaxResumeIterations : kFastMpMaxSubspaceIterations;
  Mask converged = Mask{} != Mask{};  // all false
  Vec ritz[kMaxP][kMaxP];             // last Rayleigh-Ritz matrix X^T S X
  for (int j = 0; j < P; ++j) {
    for (int k = 0; k < P; ++k) ritz[j][k] = Splat(0.0);
  }
  const Vec noise_scale =
      Splat(kSubspaceKappa * kSubspaceKappa / ((n - P) * double(n - P)));
  const Vec floor2 = Splat(kSubspaceFloor * kSubspaceFloor) * trace * trace;
  // Path-count certificate (P > 1, count wanted): for orthonormal x with
  // B = x^T S x and d_1 >= d_2 >= ... its sorted diagonal, lambda_1 >= d_1,
  // and the sum of the top m eigenvalues >= d_1 + ... + d_m (Ky Fan), so
  // lambda_{m+1} <= trace S - (d_1 + ... + d_m). When that is
  // <= threshold^2 d_1, s_{m+1} <= threshold s_1: at most m paths.
  const bool count_paths = shape.eigenvalues && P > 1;
  const Vec threshold2 = Splat(shape.count_threshold * shape.count_threshold);
  Vec count_bound = Splat(static_cast<double>(P));
  int iteration = 0;
  for (; !shape.exact && iteration < max_iterations; ++iteration) {
    for (int k = 0; k < P; ++k) {
      for (int i = 0; i < n; ++i) {
        const Vec* row = S + i * n;
        Vec acc = Splat(0.0);
        for (int j = 0; j < n; ++j) acc += row[j] * x[k][j];
        yk[k][i] = acc;
      }
    }
    if (iteration >= 1) {
      // Rayleigh-Ritz residual of the current orthonormal x.
      Vec b[kMaxP][kMaxP];
      Vec trace_b = Splat(0.0);
      for (int j = 0; j < P; ++j) {
        for (int k = 0; k < P; ++k) {
          Vec acc = Splat(0.0);
          for (int i = 0; i < n; ++i) acc += x[j][i] * yk[k][i];
          b[j][k] = acc;
        }
        trace_b += b[j][j];
      }
      for (int j = 0; j < P; ++j) {
        for (int k = 0; k < P; ++k)
          ritz[j][k] = converged ? ritz[j][k] : b[j][k];
      }
      Vec residual2 = Splat(0.0);
      for (int k = 0; k < P; ++k) {
        for (int i = 0; i < n; ++i) {
          Vec r = yk[k][i];
          for (int j = 0; j < P; ++j) r -= x[j][i] * b[j][k];
          residual2 += r * r;
        }
      }
      const Vec rest = Max(trace - trace_b, Splat(0.0));
      converged |= residual2 <= noise_scale * rest * rest + floor2;
      if (count_paths) {
        Vec d[kMaxP];  // diagonal of B, sorted descending (P <= 3)
        for (int j = 0; j < P; ++j) d[j] = b[j][j];
        for (int j = 1; j < P; ++j) {
          for (int i = j; i > 0; --i) {
            const Vec hi = Max(d[i - 1], d[i]);
            const Vec lo = d[i - 1] < d[i] ? d[i - 1] : d[i];
            d[i - 1] = hi;
            d[i] = lo;
          }
        }
        const Vec limit = threshold2 * d[0];
        Vec bound = Splat(static_cast<double>(P));
        Vec upper = trace;
        for (int m = 1; m < P; ++m) {
          upper -= d[m - 1];
          const Mask proven = (upper <= limit) & (bound == Splat(double(P)));
          bound = proven ? Splat(static_cast<double>(m)) : bound;
        }
        const Mask open =
            ~converged & (d[0] > Splat(0.0)) & (bound < count_bound);
        count_bound = open ? bound : count_bound;
      }
    }
    Orthonormalize<P>(n, yk, rank_floor2, x, &degenerate);
    const Mask fewer = count_bound < Splat(static_cast<double>(P));
    if (All(converged | degenerate | fewer)) {
      ++iteration;
      break;
    }
  }
  if (lane0 == 0 || iteration > batch->subspace_iterations) {
    batch->subspace_iterations = iteration;  // the batch's slowest slice
  }
  const auto store_basis = [&] {
    for (int k = 0; k < P; ++k) {
      for (int i = 0; i < n; ++i) Store(batch->basis[k][i] + lane0, x[k][i]);
    }
  };
  if (kept && !shape.exact) store_basis();
  const Mask fewer =
      (count_bound < Splat(static_cast<double>(P))) & ~converged & ~degenerate;
  Store(batch->count_bound + lane0,
        fewer ? count_bound : Splat(static_cast<double>(P)));
  if (!shape.exact && All(degenerate | fewer)) {
    // Nothing left to solve in this call (e.g. every lane has fewer paths).
    for (int k = 0; k < P; ++k) Store(batch->eigenvalue[k] + lane0, Splat(0.0));
    Store(batch->solved + lane0, Splat(0.0));
    Store(batch->unconverged + lane0, Splat(0.0));
    return;
  }
  // Top-P eigenvalues of S (for the path-count rule): those of the Ritz
  // matrix, by the same Jacobi on the P x P problem.
  Vec values[kMaxP];
  for (int k = 0; k < P; ++k) values[k] = Splat(0.0);
  if (shape.eigenvalues && !shape.exact) {
    Vec small[kMaxP * kMaxP];
    for (int j = 0; j < P; ++j) {
      for (int k = 0; k < P; ++k) {
        small[j * P + k] = Splat(0.5) * (ritz[j][k] + ritz[k][j]);
      }
    }
    Vec unused[kMaxP][kMaxN];
    JacobiTopEigenvectors<P>(P, small, unused, values);
  }
  Mask unconverged = Mask{} != Mask{};  // all false
  if (shape.exact) {
    // Lanes the iteration did not converge on in an earlier call (clustered
    // eigenvalues: fewer paths in the scene than P, or model mismatch): the
    // exact top-P eigenvectors by cyclic Jacobi. The caller gathers such
    // lanes from many batches, so this costly solver runs on full batches.
    Vec exact_values[kMaxP];
    JacobiTopEigenvectors<P>(n, S, x, exact_values);
    for (int k = 0; k < P; ++k) values[k] = exact_values[k];
    if (kept) store_basis();
  } else {
    unconverged = ~converged & ~degenerate & ~fewer;
    degenerate |= unconverged | fewer;
    if (!kept && !All(~unconverged)) store_basis();
  }

  // 3. V = Q E (rows 0..L) and the shift-invariance matrix Phi.
  CVec v[kMaxN][kMaxP];
  for (int k = 0; k < P; ++k) {
    for (int i = 0; i < m; ++i) {
      const Vec re = x[k][i] * s2;
      const Vec im = x[k][mp + i] * s2;
      v[i][k] = {re, im};
      v[n - 1 - i][k] = {re, -im};
    }
    if (odd) v[m][k] = Real(x[k][m]);
  }
  CVec a[kMaxP][kMaxP];
  const int pairs = L / 2;
  for (int j = 0; j < P; ++j) {
    for (int k = j; k < P; ++k) {
      CVec acc = Zero();
      for (int i = 0; i < pairs; ++i) {
        acc = Add(acc, ConjMul(v[i][j], v[i + 1][k]));
        acc = Add(acc, ConjMul(v[i][k], v[i + 1][j]));
      }
      if (L % 2 != 0) acc = Add(acc, ConjMul(v[pairs][j], v[pairs + 1][k]));
      a[j][k] = acc;
      a[k][j] = acc;
    }
  }
  // V1^H V1 = I - w w^H with w_j = V(0, j).
  Vec ww = Splat(0.0);
  for (int j = 0; j < P; ++j) ww += Abs2(v[0][j]);
  const Vec den = Splat(1.0) - ww;
  degenerate |= ~(den > Splat(kMinPencilDenominator));
  const Vec inv_den = Splat(1.0) / Max(den, Splat(kMinPencilDenominator));
  CVec phi[kMaxP][kMaxP];
  for (int k = 0; k < P; ++k) {
    CVec t = Zero();
    for (int j = 0; j < P; ++j) t = Add(t, ConjMul(v[0][j], a[j][k]));
    t = Scale(t, inv_den);
    for (int j = 0; j < P; ++j) phi[j][k] = Add(a[j][k], Mul(v[0][j], t));
  }

  // 4. Eigenvalues of Phi.
  CVec root[kMaxP];
  if constexpr (P == 1) {
    root[0] = phi[0][0];
  } else if constexpr (P == 2) {
    const CVec half_trace = Scale(Add(phi[0][0], phi[1][1]), Splat(0.5));
    const CVec det = Sub(Mul(phi[0][0], phi[1][1]), Mul(phi[0][1], phi[1][0]));
    const CVec disc = Sqrt(Sub(Mul(half_trace, half_trace), det));
    root[0] = Add(half_trace, disc);
    root[1] = Sub(half_trace, disc);
  } else {
    // lambda^3 + c2 lambda^2 + c1 lambda + c0.
    const CVec zero = Zero();
    const CVec tr = Add(Add(phi[0][0], phi[1][1]), phi[2][2]);
    const CVec m01 = Sub(Mul(phi[0][0], phi[1][1]), Mul(phi[0][1], phi[1][0]));
    const CVec m02 = Sub(Mul(phi[0][0], phi[2][2]), Mul(phi[0][2], phi[2][0]));
    const CVec m12 = Sub(Mul(phi[1][1], phi[2][2]), Mul(phi[1][2], phi[2][1]));
    const CVec minors = Add(Add(m01, m02), m12);
    const CVec cof0 = Sub(Mul(phi[1][1], phi[2][2]), Mul(phi[1][2], phi[2][1]));
    const CVec cof1 = Sub(Mul(phi[1][0], phi[2][2]), Mul(phi[1][2], phi[2][0]));
    const CVec cof2 = Sub(Mul(phi[1][0], phi[2][1]), Mul(phi[1][1], phi[2][0]));
    const CVec det = Add(Sub(Mul(phi[0][0], cof0), Mul(phi[0][1], cof1)),
                         Mul(phi[0][2], cof2));
    const CVec p2 = Sub(zero, tr);  // -trace
    const CVec p1 = minors;
    const CVec p0 = Sub(zero, det);  // -det
    // Start points on the unit circle (the roots' home when |z| = 1).
    root[0] = {Splat(0.92106099400288508), Splat(0.38941834230865049)};
    root[1] = {Splat(-0.79780005567219766), Splat(0.60292170562826290)};
    root[2] = {Splat(-0.12326093833068742), Splat(-0.99237404793691339)};
    Vec step2 = Splat(0.0);
    for (int it = 0; it < kMaxRootIterations; ++it) {
      step2 = Splat(0.0);
      for (int k = 0; k < 3; ++k) {
        const CVec z = root[k];
        CVec p = Add(z, p2);
        p = Add(Mul(p, z), p1);
        p = Add(Mul(p, z), p0);
        const CVec d =
            Mul(Sub(z, root[(k + 1) % 3]), Sub(z, root[(k + 2) % 3]));
        const CVec dz = Div(p, d);
        root[k] = Sub(z, dz);
        step2 = Max(step2, Abs2(dz));
      }
      if (All((step2 <= Splat(kRootStep2)) | degenerate)) break;
    }
    degenerate |= ~(step2 <= Splat(kRootAccept2));
  }

  // Unit-modulus roots u_k = exp(+j s w0 t_k); z_k = conj(u_k).
  CVec u[kMaxP];
  for (int k = 0; k < P; ++k) {
    const Vec mag2 = Abs2(root[k]);
    degenerate |= ~(mag2 > Splat(kMinRootModulus2));
    u[k] =
        Scale(root[k], Splat(1.0) / Sqrt(Max(mag2, Splat(kMinRootModulus2))));
  }

  // 5. Least-squares amplitudes: G a = b, G = V^H V, b = V^H y with
  //    V(i, k) = z_k^i.
  CVec rhs[kMaxP];
  for (int k = 0; k < P; ++k) {
    CVec acc = y[N - 1];
    for (int i = N - 2; i >= 0; --i) acc = Add(Mul(acc, u[k]), y[i]);
    rhs[k] = acc;
  }
  CVec gram[kMaxP][kMaxP];
  for (int j = 0; j < P; ++j) {
    gram[j][j] = Real(Splat(static_cast<double>(N)));
    for (int k = j + 1; k < P; ++k) {
      const CVec q = ConjMul(u[k], u[j]);  // u_j conj(u_k)
      CVec power = q;
      CVec acc = Add(Real(Splat(1.0)), q);
      for (int i = 2; i < N; ++i) {
        power = Mul(power, q);
        acc = Add(acc, power);
      }
      gram[j][k] = acc;
      gram[k][j] = Conj(acc);
    }
  }
  // Cholesky G = C C^H (C lower, real diagonal).
  CVec c[kMaxP][kMaxP];
  Vec inv_diag[kMaxP];
  const Vec pivot_floor = Splat(kMinCholeskyPivot * N);
  for (int j = 0; j < P; ++j) {
    Vec d = gram[j][j].re;
    for (int k = 0; k < j; ++k) d -= Abs2(c[j][k]);
    degenerate |= ~(d > pivot_floor);
    const Vec diag = Sqrt(Max(d, pivot_floor));
    inv_diag[j] = Splat(1.0) / diag;
    for (int i = j + 1; i < P; ++i) {
      CVec s = gram[i][j];
      for (int k = 0; k < j; ++k) s = Sub(s, Mul(c[i][k], Conj(c[j][k])));
      c[i][j] = Scale(s, inv_diag[j]);
    }
  }
  CVec w[kMaxP];
  for (int i = 0; i < P; ++i) {
    CVec s = rhs[i];
    for (int k = 0; k < i; ++k) s = Sub(s, Mul(c[i][k], w[k]));
    w[i] = Scale(s, inv_diag[i]);
  }
  CVec amp[kMaxP];
  for (int i = P - 1; i >= 0; --i) {
    CVec s = w[i];
    for (int k = i + 1; k < P; ++k) s = Sub(s, ConjMul(c[k][i], amp[k]));
    amp[i] = Scale(s, inv_diag[i]);
  }
  // Residual of the explicit fit.
  CVec power[kMaxP];
  for (int k = 0; k < P; ++k) power[k] = Real(Splat(1.0));
  Vec residual2 = Splat(0.0);
  for (int i = 0; i < N; ++i) {
    CVec r = y[i];
    for (int k = 0; k < P; ++k) {
      r = Sub(r, Mul(amp[k], power[k]));
      power[k] = Mul(power[k], Conj(u[k]));
    }
    residual2 += Abs2(r);
  }
  const Vec residual = Sqrt(residual2 / Max(y2, Splat(1e-300)));
  degenerate |= ~Finite(residual);

  for (int k = 0; k < P; ++k) {
    const Vec magnitude = Sqrt(Abs2(amp[k]));
    degenerate |= ~Finite(magnitude);
    Store(batch->root_phase[k] + lane0, Atan2(u[k].im, u[k].re));
    Store(batch->amplitude[k] + lane0, magnitude);
  }
  Store(batch->residual + lane0, residual);
  for (int k = 0; k < P; ++k) Store(batch->eigenvalue[k] + lane0, values[k]);
  Store(batch->solved + lane0, degenerate ? Splat(0.0) : Splat(1.0));
  Store(batch->unconverged + lane0, unconverged ? Splat(1.0) : Splat(0.0));
}

// The default plan of the sensor (N = 16 coefficients, L = N / 2) gets its
// own compiled instance; any other shape runs the generic one. Each slice of
// W lanes is solved on its own (its loops stop when its lanes are done).
template <int P>
void SolveShape(const FastMpShape& shape, FastMpBatch* batch) {
  for (int lane0 = 0; lane0 < kFastMpLanes; lane0 += W) {
    if (shape.coefficients == 16 && shape.pencil == 8) {
      Solve<P, 16, 8>(shape, lane0, batch);
    } else {
      Solve<P>(shape, lane0, batch);
    }
  }
}

}  // namespace
}  // namespace TOF_FAST_MP_NAMESPACE

void TOF_FAST_MP_ENTRY(const FastMpShape& shape, FastMpBatch* batch) {
  switch (shape.paths) {
    case 1:
      TOF_FAST_MP_NAMESPACE::SolveShape<1>(shape, batch);
      break;
    case 2:
      TOF_FAST_MP_NAMESPACE::SolveShape<2>(shape, batch);
      break;
    case 3:
      TOF_FAST_MP_NAMESPACE::SolveShape<3>(shape, batch);
      break;
    default:
      for (int lane = 0; lane < kFastMpLanes; ++lane) batch->solved[lane] = 0;
      break;
  }
}

}  // namespace tof::internal
