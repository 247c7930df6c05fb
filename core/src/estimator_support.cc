#include "estimator_support.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <string>

#include "tof/units.h"

namespace tof::internal {

Status CheckEstimateInput(std::string_view estimator,
                          const Eigen::Ref<const PhasorVector>& x,
                          int expected_size,
                          int max_paths,
                          int max_supported_paths) {
  const std::string name(estimator);
  if (x.size() != expected_size) {
    return InvalidArgument(
        name + ": expected " + std::to_string(expected_size) +
        " coefficients (one per frequency), got " + std::to_string(x.size()));
  }
  if (max_paths < 1 || max_paths > max_supported_paths) {
    return InvalidArgument(name + ": max_paths " + std::to_string(max_paths) +
                           " is not in [1, " +
                           std::to_string(max_supported_paths) + "] for " +
                           std::to_string(expected_size) + " frequencies");
  }
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i].real()) || !std::isfinite(x[i].imag())) {
      return InvalidArgument(name + ": coefficient " + std::to_string(i) +
                             " is not finite");
    }
  }
  return Status::Ok();
}

int ChoosePencilParameter(int requested, int n, int p) {
  const int upper = n - (p + 1) / 2;
  const int l = requested > 0 ? requested : n / 2;
  return std::clamp(l, std::min(p, upper), upper);
}

double WrapDelay(double delay_s, double period_s) {
  double t = std::fmod(delay_s, period_s);
  if (t < 0) t += period_s;
  if (t >= period_s) t -= period_s;  // fmod rounding at the boundary
  return t;
}

void FitAmplitudes(const FrequencyPlan& plan,
                   const Eigen::Ref<const PhasorVector>& x,
                   bool set_amplitudes,
                   PixelPaths* paths) {
  const int n = plan.size();
  const int p = paths->count;
  const double norm = x.norm();
  if (p == 0) {
    paths->residual = norm > 0 ? 1.0 : 0.0;
    return;
  }
  constexpr int kMaxClosedForm = 64;
  if (p == 1 && n <= kMaxClosedForm) {
    // One path: the least-squares amplitude of x ~ a v, v_l =
    // exp(-j w_l t), is v^H x / v^H v, in closed form (no QR, no
    // allocation); the same solution as the general case below.
    const double t = DepthToDelay(paths->depth_m[0]);
    // On a uniform plan v_{l+1} = v_l exp(-j s w0 t): one complex product
    // per entry instead of a sine and a cosine (rounding grows by ~1 ulp
    // per step, far below any noise).
    const int step = plan.HarmonicStep();
    const Complex shift =
        step > 0
            ? std::polar(1.0, -kTwoPi * plan.base_frequency_hz() * step * t)
            : Complex(0);
    Complex v[kMaxClosedForm];
    Complex vhx = 0;
    double vhv = 0;
    for (int l = 0; l < n; ++l) {
      v[l] = l > 0 && step > 0
                 ? v[l - 1] * shift
                 : std::polar(1.0, -plan.angular_frequency(l) * t);
      vhx += std::conj(v[l]) * x[l];
      vhv += std::norm(v[l]);
    }
    const Complex a = vhx / vhv;
    if (set_amplitudes) paths->amplitude[0] = std::abs(a);
    double r2 = 0;
    for (int l = 0; l < n; ++l) r2 += std::norm(x[l] - a * v[l]);
    paths->residual = norm > 0 ? std::sqrt(r2) / norm : 0.0;
    return;
  }
  PhasorMatrix v(n, p);
  for (int k = 0; k < p; ++k) {
    const double t = DepthToDelay(paths->depth_m[k]);
    for (int l = 0; l < n; ++l) {
      v(l, k) = std::polar(1.0, -plan.angular_frequency(l) * t);
    }
  }
  const PhasorVector a = v.colPivHouseholderQr().solve(x);
  if (set_amplitudes) {
    for (int k = 0; k < p; ++k) paths->amplitude[k] = std::abs(a[k]);
  }
  paths->residual = norm > 0 ? (x - v * a).norm() / norm : 0.0;
}

}  // namespace tof::internal
