#include "tof/path_polish.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "polish_schedule.h"
#include "tof/units.h"

namespace tof {
namespace {

// Largest stacked row count (2N) served by the stack-allocated kernels.
constexpr int kMaxFixedRows = 64;
using internal::kDampingFactor;
using internal::kDampingFloor;
using internal::kMaxDamping;
using internal::kMinGramReciprocalCondition;

// Variable-projection kernel for P paths (PT, or Eigen::Dynamic) with MT
// linear amplitude parameters (P for real, 2P for complex amplitudes).
// Parameters are depths in metres; the model's angular frequency per metre
// of depth is k_l = 2 w_l / c.
template <int PT, int MT, int MaxR>
class VarProKernel {
 public:
  using MatA =
      Eigen::Matrix<double, Eigen::Dynamic, MT, Eigen::ColMajor, MaxR, MT>;
  using MatJ =
      Eigen::Matrix<double, Eigen::Dynamic, PT, Eigen::ColMajor, MaxR, PT>;
  using VecR =
      Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, MaxR, 1>;
  using VecM = Eigen::Matrix<double, MT, 1>;
  using MatM = Eigen::Matrix<double, MT, MT>;
  using VecP = Eigen::Matrix<double, PT, 1>;
  using MatP = Eigen::Matrix<double, PT, PT>;

  VarProKernel(const FrequencyPlan& plan,
               const Eigen::Ref<const PhasorVector>& x,
               int paths,
               bool complex_amplitudes)
      : n_(plan.size()),
        p_(paths),
        m_(complex_amplitudes ? 2 * paths : paths),
        complex_(complex_amplitudes),
        k_(n_),
        b_(2 * n_) {
    for (int l = 0; l < n_; ++l) {
      k_[l] = 2.0 * plan.angular_frequency(l) / kSpeedOfLightMps;
      b_(l) = x(l).real();
      b_(n_ + l) = x(l).imag();
    }
  }

  // Linear fit at `depths`: fills a_, r_ (= b - A a), A_, gram_ solver;
  // returns the cost ||r||^2, or +inf when the columns are dependent.
  double Fit(const VecP& depths) {
    BuildA(depths);
    gram_.compute(A_.transpose() * A_);
    // Cholesky: the squared diagonal of L tracks the Gram matrix's
    // conditioning (a dependent column leaves a vanishing pivot).
    if (gram_.info() != Eigen::Success) {
      return std::numeric_limits<double>::infinity();
    }
    const auto pivots = gram_.matrixLLT().diagonal().array().square().eval();
    if (!(pivots.minCoeff() >
          kMinGramReciprocalCondition * pivots.maxCoeff())) {
      return std::numeric_limits<double>::infinity();
    }
    a_ = gram_.solve(A_.transpose() * b_);
    r_ = b_ - A_ * a_;
    const double cost = r_.squaredNorm();
    return std::isfinite(cost) ? cost : std::numeric_limits<double>::infinity();
  }

  // Kaufman's approximation of the Jacobian of the projected residual with
  // respect to the depths, at the last Fit: J_k = -P_perp (dA/dd_k) a.
  void Jacobian(const VecP& depths, MatJ* jac) const {
    jac->resize(2 * n_, p_);
    for (int q = 0; q < p_; ++q) {
      const double d = depths(q);
      const double ar = a_(q);
      const double ai = complex_ ? a_(p_ + q) : 0.0;
      for (int l = 0; l < n_; ++l) {
        // z = exp(-j k d); model column for a real part [Re z; Im z], for an
        // imaginary part [-Im z; Re z]; dz/dd = -j k z.
        const double c = std::cos(k_[l] * d);
        const double s = std::sin(k_[l] * d);
        // Re z = c, Im z = -s. d(Re z)/dd = -k s, d(Im z)/dd = -k c.
        const double dre = -k_[l] * s;
        const double dim = -k_[l] * c;
        // d/dd of ar * [Re z; Im z] + ai * [-Im z; Re z].
        (*jac)(l, q) = ar * dre - ai * dim;
        (*jac)(n_ + l, q) = ar * dim + ai * dre;
      }
    }
    // Project out the span of A: J <- -(J - A G^-1 A^T J).
    const Eigen::Matrix<double, MT, PT> coeff =
        gram_.solve(A_.transpose() * (*jac));
    *jac = A_ * coeff - *jac;
  }

  // The part of the projected cost's Hessian that Gauss-Newton (J^T J)
  // leaves out, along each path's own depth, at the last Fit: with m_q the
  // path's share of the model (A's columns of path q times their
  // amplitudes, stacked [Re; Im]) and d^2 m_q / dd_q^2 = -k^2 m_q,
  //   T_q = -r^T d^2 m_q / dd_q^2 = sum_l k_l^2 (r_l m_q,l + r_N+l m_q,N+l),
  // half the residual's curvature along d_q. The exact Hessian (half) of the
  // cost with the amplitudes projected out is J^T J + diag(T) plus terms in
  // r^T dA_q/dd_q (A_q: path q's columns), the gradient over d_q divided
  // by the amplitude, which vanish with the gradient at the minimum; so with
  // diag(T) alone the descent converges quadratically where the residual is
  // large, where J^T J alone converges linearly.
  void Curvature(VecP* curvature) const {
    curvature->resize(p_);
    for (int q = 0; q < p_; ++q) {
      double sum = 0.0;
      for (int l = 0; l < n_; ++l) {
        double m_re = A_(l, q) * a_(q);
        double m_im = A_(n_ + l, q) * a_(q);
        if (complex_) {
          m_re += A_(l, p_ + q) * a_(p_ + q);
          m_im += A_(n_ + l, p_ + q) * a_(p_ + q);
        }
        sum += k_[l] * k_[l] * (r_(l) * m_re + r_(n_ + l) * m_im);
      }
      (*curvature)(q) = sum;
    }
  }

  const VecM& amplitudes() const { return a_; }
  // Reflectivities are non-negative: with real amplitudes, a_k < 0 is the
  // same path shifted by half a period (exp(-j w (t + T/2)) = -exp(-j w t)
  // when every harmonic is odd, e.g. N = 1), not a physical solution.
  // True for complex amplitudes. Refers to the last Fit.
  bool Physical() const { return complex_ || (a_.array() >= 0.0).all(); }
  const VecR& residual() const { return r_; }
  double signal_norm() const { return b_.norm(); }
  int frequencies() const { return n_; }
  int amplitude_parameters() const { return m_; }  // P real, 2P complex

 private:
  void BuildA(const VecP& depths) {
    A_.resize(2 * n_, m_);
    for (int q = 0; q < p_; ++q) {
      for (int l = 0; l < n_; ++l) {
        const double c = std::cos(k_[l] * depths(q));
        const double s = std::sin(k_[l] * depths(q));
        A_(l, q) = c;        // Re z
        A_(n_ + l, q) = -s;  // Im z
        if (complex_) {
          A_(l, p_ + q) = s;       // -Im z
          A_(n_ + l, p_ + q) = c;  // Re z
        }
      }
    }
  }

  int n_;
  int p_;
  int m_;
  bool complex_;
  std::vector<double> k_;
  VecR b_;
  MatA A_;
  VecM a_;
  VecR r_;
  Eigen::LLT<MatM> gram_;
};

// PolishOptions' stopping test on a proposed step: every |step_q| below
// depth_tolerance_m, or below depth_tolerance_sigma standard errors,
// step_q^2 (J^T J)_qq <= sigma^2 cost / (2N - p - m), for an N-frequency
// fit of p depths and m real amplitude parameters (2N real observations).
template <typename MatP, typename VecP>
bool StepConverged(const PolishOptions& options,
                   int p,
                   int m,
                   int n,
                   const MatP& jtj,
                   double cost,
                   const VecP& step) {
  const double dof = std::max(1, 2 * n - p - m);
  const double noise2 = options.depth_tolerance_sigma *
                        options.depth_tolerance_sigma * cost / dof;
  for (int q = 0; q < p; ++q) {
    const bool small = std::abs(step(q)) < options.depth_tolerance_m ||
                       step(q) * step(q) * jtj(q, q) <= noise2;
    if (!small) return false;
  }
  return true;
}

// Levenberg-Marquardt on the depths from `*depths` (whose cost is
// `start_cost`); returns the final cost and leaves the best depths in
// `*depths`. A restart's descent passes the cost of the fit it tries to
// improve as `restart_of` and stops at the probes of path_polish.h
// (kPolishRestartProbeSteps / kPolishRestartAbandonRatio).
template <typename Kernel>
double LevenbergMarquardt(
    const PolishOptions& options,
    int p,
    Kernel* kernel,
    typename Kernel::VecP* depths,
    double start_cost,
    double restart_of = std::numeric_limits<double>::infinity()) {
  double cost = start_cost;
  double damping = -1.0;  // set from J^T J on the first iteration
  typename Kernel::MatJ jac;
  typename Kernel::VecP best = *depths;
  kernel->Fit(best);
  for (int it = 0; it < options.max_iterations; ++it) {
    kernel->Jacobian(best, &jac);
    const typename Kernel::MatP jtj = jac.transpose() * jac;
    const typename Kernel::VecP jtr = jac.transpose() * kernel->residual();
    typename Kernel::VecP curvature;
    kernel->Curvature(&curvature);
    if (damping < 0.0) damping = options.initial_damping * jtj.trace() / p;
    bool accepted = false;
    while (!accepted && damping <= kMaxDamping * (1.0 + jtj.trace())) {
      // Newton's system (J^T J + diag(T), see Kernel::Curvature) where it
      // is positive definite at this damping, else Gauss-Newton's.
      typename Kernel::MatP lhs = jtj;
      lhs.diagonal() += curvature;
      lhs.diagonal().array() += damping;
      Eigen::LLT<typename Kernel::MatP> llt(lhs);
      if (llt.info() != Eigen::Success) {
        lhs = jtj;
        lhs.diagonal().array() += damping;
        llt.compute(lhs);
      }
      if (llt.info() != Eigen::Success) break;
      const typename Kernel::VecP step = -llt.solve(jtr);
      if (!step.allFinite()) break;
      const typename Kernel::VecP trial = best + step;
      const double trial_cost = kernel->Fit(trial);
      // Converged once a proposed step moves every depth by less than the
      // tolerance, taken if it lowers the cost: a smaller one would not
      // move the answer by more, and a rejected one means the gradient is
      // at the cost's rounding level.
      const bool converged = StepConverged(options,
                                           p,
                                           kernel->amplitude_parameters(),
                                           kernel->frequencies(),
                                           jtj,
                                           cost,
                                           step);
      if (trial_cost < cost) {
        accepted = true;
        best = trial;
        cost = trial_cost;
        damping /= kDampingFactor;
        if (converged) it = options.max_iterations;
      } else if (converged) {
        break;
      } else {
        damping = damping == 0.0 ? kDampingFloor : damping * kDampingFactor;
      }
    }
    if (!accepted) break;  // no descent direction left: at a minimum
    kernel->Fit(best);     // Jacobian of the next iteration needs this fit
    bool abandoned = false;
    for (int i = 0; i < kPolishRestartProbes; ++i) {
      abandoned |= it + 1 == kPolishRestartProbeSteps[i] &&
                   cost > kPolishRestartAbandonRatio[i] * restart_of;
    }
    if (abandoned) break;
  }
  *depths = best;
  return cost;
}

// The strongest peak of the residual's periodogram.
struct ResidualPeak {
  double depth_m = 0.0;  // where it is (first maximum in grid order)
  double power = -1.0;   // |sum_l r_l exp(+j w_l t)|^2 there
};

// The strongest peak of |sum_l r_l exp(+j w_l t)|^2 over a grid of
// kPolishRestartGridPerFrequency * N points per unambiguous range;
// `residual` is the stacked [Re; Im] residual.
template <typename Vec>
ResidualPeak FindResidualPeak(const FrequencyPlan& plan,
                              const Vec& residual,
                              double range_m) {
  const int n = plan.size();
  const int grid = kPolishRestartGridPerFrequency * n;
  ResidualPeak peak;
  for (int g = 0; g < grid; ++g) {
    const double d = range_m * g / grid;
    const double t = DepthToDelay(d);
    double re = 0.0;
    double im = 0.0;
    for (int l = 0; l < n; ++l) {
      const double phase = plan.angular_frequency(l) * t;
      const double c = std::cos(phase);
      const double s = std::sin(phase);
      // (r_re + j r_im) (c + j s)
      re += residual(l) * c - residual(n + l) * s;
      im += residual(l) * s + residual(n + l) * c;
    }
    const double power = re * re + im * im;
    if (power > peak.power) {
      peak.power = power;
      peak.depth_m = d;
    }
  }
  return peak;
}

template <int PT, int MT, int MaxR>
void Polish(const FrequencyPlan& plan,
            const Eigen::Ref<const PhasorVector>& x,
            const PolishOptions& options,
            PixelPaths* inout) {
  using Kernel = VarProKernel<PT, MT, MaxR>;
  const int p = inout->count;
  const bool complex = options.amplitude_model == AmplitudeModel::kComplex;
  Kernel kernel(plan, x, p, complex);
  const double norm = kernel.signal_norm();
  if (norm == 0.0) return;  // no signal: nothing to fit

  typename Kernel::VecP depths;
  depths.resize(p);
  for (int q = 0; q < p; ++q) depths(q) = inout->depth_m[q];
  const double start_cost = kernel.Fit(depths);
  if (!std::isfinite(start_cost)) return;  // degenerate start: keep it

  typename Kernel::VecP best = depths;
  double cost = LevenbergMarquardt(options, p, &kernel, &best, start_cost);
  kernel.Fit(best);
  if (!kernel.Physical()) cost = std::numeric_limits<double>::infinity();

  // Restarts: a weak path the estimator misplaced sits in a different basin
  // of the cost. Move each path in turn to the strongest peak of the
  // residual's periodogram and descend again; keep the best physical fit.
  // A round runs only while that peak is coherent (PolishOptions::
  // restart_coherence): peak power > coherence * N * ||r||^2.
  const double range = plan.unambiguous_range_m();
  for (int restart = 0; restart < options.residual_restarts; ++restart) {
    const double residual_power = kernel.Fit(best);
    const ResidualPeak found = FindResidualPeak(plan, kernel.residual(), range);
    if (options.restart_coherence > 0.0 &&
        !(found.power >
          options.restart_coherence * plan.size() * residual_power)) {
      break;  // white residual: the fit has no missed path to recover
    }
    const double peak = found.depth_m;
    typename Kernel::VecP best_round = best;
    double cost_round = cost;
    for (int q = 0; q < p; ++q) {
      typename Kernel::VecP trial = best;
      trial(q) = peak;
      const double trial_start = kernel.Fit(trial);
      if (!std::isfinite(trial_start)) continue;
      double trial_cost =
          LevenbergMarquardt(options, p, &kernel, &trial, trial_start, cost);
      kernel.Fit(trial);
      if (!kernel.Physical()) continue;
      if (trial_cost < cost_round) {
        cost_round = trial_cost;
        best_round = trial;
      }
    }
    if (!(cost_round < cost)) break;
    cost = cost_round;
    best = best_round;
  }
  if (!(cost < start_cost)) return;  // keep the estimator's answer

  // Refit at the accepted depths (the last Fit may have been a rejected
  // trial) and write the polished paths.
  cost = kernel.Fit(best);
  const auto& a = kernel.amplitudes();
  for (int q = 0; q < p; ++q) {
    inout->depth_m[q] = WrapDepth(best(q), range);
    inout->amplitude[q] = complex ? std::hypot(a(q), a(p + q)) : std::abs(a(q));
  }
  inout->residual = std::sqrt(cost) / norm;
  SortPathsByDepth(inout);
}

}  // namespace

Status ValidatePolishOptions(const PolishOptions& options) {
  if (options.max_iterations < 1) {
    return InvalidArgument("polish max_iterations must be >= 1, got " +
                           std::to_string(options.max_iterations));
  }
  if (!(options.depth_tolerance_m >= 0.0) ||
      !std::isfinite(options.depth_tolerance_m)) {
    return InvalidArgument("polish depth_tolerance_m must be finite and >= 0");
  }
  if (!(options.depth_tolerance_sigma >= 0.0) ||
      !std::isfinite(options.depth_tolerance_sigma)) {
    return InvalidArgument(
        "polish depth_tolerance_sigma must be finite and >= 0");
  }
  if (options.residual_restarts < 0) {
    return InvalidArgument("polish residual_restarts must be >= 0, got " +
                           std::to_string(options.residual_restarts));
  }
  if (!(options.initial_damping >= 0.0) ||
      !std::isfinite(options.initial_damping)) {
    return InvalidArgument("polish initial_damping must be finite and >= 0");
  }
  if (!(options.restart_coherence >= 0.0 && options.restart_coherence < 1.0)) {
    return InvalidArgument(
        "polish restart_coherence must be in [0, 1) (a share of the "
        "residual's energy; 0 = always restart), got " +
        std::to_string(options.restart_coherence));
  }
  if (options.amplitude_model != AmplitudeModel::kReal &&
      options.amplitude_model != AmplitudeModel::kComplex) {
    return InvalidArgument("polish amplitude_model is not a known model");
  }
  return Status::Ok();
}

Status PolishPaths(const FrequencyPlan& plan,
                   const Eigen::Ref<const PhasorVector>& x,
                   const PolishOptions& options,
                   PixelPaths* inout) {
  TOF_RETURN_IF_ERROR(ValidatePolishOptions(options));
  if (inout == nullptr) return InvalidArgument("polish: paths pointer is null");
  const int n = plan.size();
  if (x.size() != n) {
    return InvalidArgument("polish: x has " + std::to_string(x.size()) +
                           " coefficients but the plan has " +
                           std::to_string(n) + " frequencies");
  }
  if (!x.allFinite()) {
    return InvalidArgument("polish: x holds NaN or Inf");
  }
  const int p = inout->count;
  if (p == 0) return Status::Ok();
  if (p < 0 || p > kMaxPaths) {
    return InvalidArgument("polish: path count " + std::to_string(p) +
                           " is outside 0.." + std::to_string(kMaxPaths));
  }
  const bool complex = options.amplitude_model == AmplitudeModel::kComplex;
  const int params = complex ? 3 * p : 2 * p;
  if (params > 2 * n) {
    return OutOfRange("polish: " + std::to_string(p) + " paths need " +
                      std::to_string(params) + " real parameters but " +
                      std::to_string(n) + " frequencies give only " +
                      std::to_string(2 * n) + " real observations");
  }
  for (int q = 0; q < p; ++q) {
    if (!std::isfinite(inout->depth_m[q])) {
      return InvalidArgument("polish: starting depth of path " +
                             std::to_string(q) + " is not finite");
    }
  }

  constexpr int kDyn = Eigen::Dynamic;
  if (2 * n <= kMaxFixedRows) {
    if (!complex) {
      switch (p) {
        case 1:
          Polish<1, 1, kMaxFixedRows>(plan, x, options, inout);
          break;
        case 2:
          Polish<2, 2, kMaxFixedRows>(plan, x, options, inout);
          break;
        case 3:
          Polish<3, 3, kMaxFixedRows>(plan, x, options, inout);
          break;
        default:
          Polish<kDyn, kDyn, kDyn>(plan, x, options, inout);
      }
    } else {
      switch (p) {
        case 1:
          Polish<1, 2, kMaxFixedRows>(plan, x, options, inout);
          break;
        case 2:
          Polish<2, 4, kMaxFixedRows>(plan, x, options, inout);
          break;
        case 3:
          Polish<3, 6, kMaxFixedRows>(plan, x, options, inout);
          break;
        default:
          Polish<kDyn, kDyn, kDyn>(plan, x, options, inout);
      }
    }
  } else {
    Polish<kDyn, kDyn, kDyn>(plan, x, options, inout);
  }
  return Status::Ok();
}

}  // namespace tof
