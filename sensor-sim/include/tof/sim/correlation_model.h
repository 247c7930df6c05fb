#pragma once
// The instrument response: for plan entry i (harmonic l), the correlation
// c_l(tau) between the received light pulse train, delayed by tau, and the
// subpixel's demodulation signal. It is periodic in T_l = 1 / (l f0).
//
// Tap model (2-tap pixel, charge conserving): in subframe s (demodulation
// shifted by theta_s = 0 or pi/2 of its own period) a path (a, t) sends
//   tap A: S a (1 + c_l(t - theta_s / w_l)) / 2
//   tap B: S a (1 - c_l(t - theta_s / w_l)) / 2
// electrons (S = SensorConfig::signal_electrons()), so
//   m(0) = A_0, m(pi) = B_0, m(pi/2) = A_1, m(3pi/2) = B_1.
// With the ideal c_l(tau) = cos(w_l tau), the four-bucket decode (tof::Decode)
// gives exactly X_l = S sum_k a_k exp(-j w_l t_k): the project's convention.
// Time zero is the centre of the light pulse (so a finite pulse attenuates but
// does not delay).
//
// Every model is stored as a Fourier series in the entry's own fundamental:
//   c_l(tau) = Re sum_{h=0..H} C_{l,h} exp(j h w_l tau)
// with C_{l,1} = 1 for the ideal sensor. Consequences for the decode (what
// the harmonics do): harmonic h of c_l adds to X_l
//   h = 4k+1: C_h* exp(-j h w_l t)          (lands on frequency +h l)
//   h = 4k+3: C_h  exp(+j h w_l t)          (conjugate: frequency -h l)
//   h = 4k+2: (1 + j) Re(C_h exp(j h w_l t)) (both +h l and -h l)
//   h = 4k  : (1 - j) Re(C_h exp(j h w_l t)) (both), h = 0: (1 - j) Re C_0
// (h = 0 is a tap imbalance, constant in t).
// Self-compensation (a complex-linear N x N operator) can only remove the
// parts that land on measured frequencies +h l <= l_max; see README.
//
// Finite pulse: a rectangular pulse of width T_p centred on t = 0 multiplies
// C_{l,h} by sinc(pi h l f0 T_p) = sin(x)/x (real: attenuation only; 0.840 for
// l = 16 with the default 5 ns pulse, 0.999 for l = 1).

#include <complex>
#include <string>
#include <vector>

#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/status.h"

namespace tof::sim {

// Highest harmonic order of c_l the model keeps.
inline constexpr int kMaxHarmonicOrder = 31;

// One higher harmonic of c_l relative to its fundamental:
//   amplitude * cos(order * w_l tau + phase_rad).
// order 1 sets the fundamental's own gain and phase (an IRF term), which
// replace the ideal 1 and 0; order 0 is a constant (tap imbalance).
struct HarmonicTerm {
  int harmonic = 1;  // l of the plan entry this term belongs to
  int order = 3;     // h, 0..kMaxHarmonicOrder
  double amplitude = 0.0;
  double phase_rad = 0.0;
};

class CorrelationModel final {
 public:
  // c_l(tau) = cos(w_l tau) for every entry (finite pulse not applied).
  static CorrelationModel Ideal(const FrequencyPlan& plan);

  // Ideal shape attenuated by a rectangular pulse of width pulse_width_s
  // (0 = Dirac). Errors: pulse width negative, non-finite or >= 1/f0.
  static StatusOr<CorrelationModel> FinitePulse(const FrequencyPlan& plan,
                                                double pulse_width_s);

  // Ideal fundamentals plus the given terms, then the finite pulse. Terms for
  // the same (harmonic, order) add up. Errors name the offending term: a
  // harmonic not in the plan, order outside [0, kMaxHarmonicOrder], amplitude
  // or phase not finite, amplitude negative.
  static StatusOr<CorrelationModel> WithHarmonics(
      const FrequencyPlan& plan,
      const std::vector<HarmonicTerm>& terms,
      double pulse_width_s);

  // The project's default "low harmonic distortion" sensor (see
  // DefaultHarmonicTerms) with the finite pulse.
  static StatusOr<CorrelationModel> DefaultDistorted(const FrequencyPlan& plan,
                                                     double pulse_width_s);
  // The default distortion terms for `plan`, documented in the .cc: a few
  // per cent of 2nd and 3rd harmonic plus a smaller 5th, with phases that
  // differ per subpixel (deterministic).
  static std::vector<HarmonicTerm> DefaultHarmonicTerms(
      const FrequencyPlan& plan);

  // A realistic instrument response: DefaultDistorted, then every component
  // C_{l,h} (h >= 1) filtered by the demodulation driver, a first-order
  // low-pass H(f) = 1 / (1 + j f / driver_cutoff_hz) at f = h l f0, and
  // delayed by a fixed per-subpixel routing skew delta_l (uniform, rms
  // skew_rms_s, deterministic): C_{l,h} *= H(h l f0) exp(-j h w_l delta_l).
  // This is the frequency-dependent scaling and phase shift of the IRF (paper
  // sec. III-A) that IRF calibration or self-compensation remove. Errors: as
  // FinitePulse, cut-off not positive, skew negative or non-finite.
  static StatusOr<CorrelationModel> Realistic(const FrequencyPlan& plan,
                                              double pulse_width_s,
                                              double driver_cutoff_hz = 200e6,
                                              double skew_rms_s = 100e-12);

  // Loads terms from a CSV file with header line
  //   harmonic,order,amplitude,phase_rad
  // (one term per line, '#' comments and blank lines ignored) and builds
  // WithHarmonics. Errors name the file, line and column: missing column,
  // non-numeric value, plus WithHarmonics' errors.
  static StatusOr<CorrelationModel> FromHarmonicsCsv(const FrequencyPlan& plan,
                                                     const std::string& path,
                                                     double pulse_width_s);

  // A tabulated (e.g. measured) correlation curve per plan entry, sampled at
  // `delays_s` (strictly increasing, spanning at least one period of every
  // entry's fundamental, i.e. last - first >= 1/(l_min f0) - one step), with
  // values[i][k] the curve of plan entry i at delays_s[k] (differential tap
  // output A - B of subframe 1 for a unit target, any units). Each curve is
  // least-squares fitted by a Fourier series in its own fundamental up to
  // order min(kMaxHarmonicOrder, samples per period / 2 - 1); all curves are
  // divided by the largest fitted fundamental magnitude, so relative
  // gains and phases between subpixels (the IRF) are kept. The curve is used
  // as measured: no extra finite-pulse filter is applied. Errors: fewer
  // than 8 delays, non-finite values, non-increasing delays (names the
  // index), wrong number of curves or samples, too short a span, all-zero.
  static StatusOr<CorrelationModel> FromTable(
      const FrequencyPlan& plan,
      const std::vector<double>& delays_s,
      const std::vector<std::vector<double>>& values);

  // Reads a table from CSV: an optional header line, then one line per delay
  //   delay_s,c_<l_1>,c_<l_2>,...,c_<l_N>
  // (N + 1 columns, plan order). Errors name the file and line: a line with
  // missing (or extra) columns, a non-numeric field, non-monotonic delays,
  // plus FromTable's errors.
  static StatusOr<CorrelationModel> FromCsv(const FrequencyPlan& plan,
                                            const std::string& path);

  const FrequencyPlan& plan() const { return plan_; }
  // "ideal", "finite-pulse", "harmonics", "realistic", "table".
  const std::string& kind() const { return kind_; }
  // Fourier coefficients C_{l,h}, h = 0..order(), of plan entry i.
  const std::vector<Complex>& coefficients(int entry) const {
    return coefficients_[entry];
  }
  int max_order() const;

  // c_l(tau) of plan entry i at delay tau (s, any real value).
  double Evaluate(int entry, double tau_s) const;

  // The complex four-bucket response of entry i to a unit path at delay t:
  //   R_i(t) = (A_0 - B_0) + j (B_1 - A_1) per electron of S,
  // i.e. the X_l a noise-free frame decodes to, divided by S * a.
  // Ideal model: exp(-j w_l t).
  Complex FourBucketResponse(int entry, double delay_s) const;

  // The fundamental's gain G_i = C_{l,1}* such that the h = 1 part of
  // FourBucketResponse is G_i exp(-j w_l t) (what an IRF calibration
  // measures); 1 for the ideal model, sinc(pi l f0 T_p) for the finite pulse.
  Complex FundamentalGain(int entry) const;
  // FundamentalGain for every entry (plan order).
  PhasorVector FundamentalGains() const;

 private:
  CorrelationModel(FrequencyPlan plan,
                   std::string kind,
                   std::vector<std::vector<Complex>> coefficients)
      : plan_(std::move(plan)),
        kind_(std::move(kind)),
        coefficients_(std::move(coefficients)) {}
  FrequencyPlan plan_;
  std::string kind_;
  std::vector<std::vector<Complex>> coefficients_;  // [entry][h]
};

}  // namespace tof::sim
