#include "tof/sim/correlation_model.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "csv.h"
#include "tof/units.h"

namespace tof::sim {
namespace {

// Smallest fundamental magnitude accepted when normalising a table.
constexpr double kMinTableFundamental = 1e-12;
// A table must cover this fraction of the longest fundamental period.
constexpr double kMinTablePeriodCoverage = 0.9;
constexpr int kMinTableSamples = 8;

double Sinc(double x) { return std::abs(x) < 1e-12 ? 1.0 : std::sin(x) / x; }

std::vector<std::vector<Complex>> IdealCoefficients(const FrequencyPlan& plan) {
  std::vector<std::vector<Complex>> c(plan.size(), std::vector<Complex>(2));
  for (auto& entry : c) entry[1] = 1.0;
  return c;
}

Status CheckPulse(const FrequencyPlan& plan, double pulse_width_s) {
  if (!std::isfinite(pulse_width_s) || pulse_width_s < 0.0 ||
      pulse_width_s >= 1.0 / plan.base_frequency_hz()) {
    return InvalidArgument("pulse width " + std::to_string(pulse_width_s) +
                           " s must be in [0, 1/f0)");
  }
  return Status::Ok();
}

// Multiplies C_{l,h} by the spectrum of a centred rectangular pulse of width
// T_p normalised to unit area: sinc(pi h l f0 T_p).
void ApplyPulse(const FrequencyPlan& plan,
                double pulse_width_s,
                std::vector<std::vector<Complex>>* c) {
  for (int i = 0; i < plan.size(); ++i) {
    for (std::size_t h = 1; h < (*c)[i].size(); ++h) {
      (*c)[i][h] *= Sinc(std::numbers::pi * static_cast<double>(h) *
                         plan.frequency_hz(i) * pulse_width_s);
    }
  }
}

}  // namespace

CorrelationModel CorrelationModel::Ideal(const FrequencyPlan& plan) {
  return CorrelationModel(plan, "ideal", IdealCoefficients(plan));
}

StatusOr<CorrelationModel> CorrelationModel::FinitePulse(
    const FrequencyPlan& plan, double pulse_width_s) {
  TOF_RETURN_IF_ERROR(CheckPulse(plan, pulse_width_s));
  auto c = IdealCoefficients(plan);
  ApplyPulse(plan, pulse_width_s, &c);
  return CorrelationModel(plan, "finite-pulse", std::move(c));
}

StatusOr<CorrelationModel> CorrelationModel::WithHarmonics(
    const FrequencyPlan& plan,
    const std::vector<HarmonicTerm>& terms,
    double pulse_width_s) {
  TOF_RETURN_IF_ERROR(CheckPulse(plan, pulse_width_s));
  auto c = IdealCoefficients(plan);
  // Order-1 terms replace the ideal fundamental: track which were set.
  std::vector<bool> fundamental_set(plan.size(), false);
  for (std::size_t t = 0; t < terms.size(); ++t) {
    const HarmonicTerm& term = terms[t];
    const std::string where = "harmonic term " + std::to_string(t) +
                              " (l = " + std::to_string(term.harmonic) +
                              ", order " + std::to_string(term.order) + ")";
    const int entry = plan.IndexOf(term.harmonic);
    if (entry < 0) {
      return InvalidArgument(where +
                             ": harmonic l = " + std::to_string(term.harmonic) +
                             " is not in the frequency plan");
    }
    if (term.order < 0 || term.order > kMaxHarmonicOrder) {
      return InvalidArgument(where + ": order outside [0, " +
                             std::to_string(kMaxHarmonicOrder) + "]");
    }
    if (!std::isfinite(term.amplitude) || term.amplitude < 0.0) {
      return InvalidArgument(where + ": amplitude " +
                             std::to_string(term.amplitude) +
                             " must be finite and >= 0");
    }
    if (!std::isfinite(term.phase_rad)) {
      return InvalidArgument(where + ": phase is not finite");
    }
    auto& coeffs = c[entry];
    if (static_cast<int>(coeffs.size()) <= term.order) {
      coeffs.resize(term.order + 1, 0.0);
    }
    const Complex value = std::polar(term.amplitude, term.phase_rad);
    if (term.order == 0) {
      // c = C_0 (real): a constant imbalance between the taps.
      coeffs[0] += term.amplitude * std::cos(term.phase_rad);
    } else if (term.order == 1 && !fundamental_set[entry]) {
      coeffs[1] = value;
      fundamental_set[entry] = true;
    } else {
      coeffs[term.order] += value;
    }
  }
  ApplyPulse(plan, pulse_width_s, &c);
  return CorrelationModel(plan, "harmonics", std::move(c));
}

std::vector<HarmonicTerm> CorrelationModel::DefaultHarmonicTerms(
    const FrequencyPlan& plan) {
  // "Low harmonic distortion" (paper sec. II, Fig. 7): the resonant
  // demodulation leaves a few per cent of 2nd and 3rd harmonic and a smaller
  // 5th. Phases differ per subpixel (each has its own driver); they are
  // fixed, spread by the golden angle so no two subpixels share one.
  constexpr double kSecond = 0.02, kThird = 0.02, kFifth = 0.01;
  constexpr double kGoldenAngle = 2.399963229728653;
  std::vector<HarmonicTerm> terms;
  for (int i = 0; i < plan.size(); ++i) {
    const int l = plan.harmonic(i);
    const double base = kGoldenAngle * l;
    terms.push_back({l, 2, kSecond, std::remainder(base, kTwoPi)});
    terms.push_back({l, 3, kThird, std::remainder(2.0 * base + 1.0, kTwoPi)});
    terms.push_back({l, 5, kFifth, std::remainder(3.0 * base + 2.0, kTwoPi)});
  }
  return terms;
}

StatusOr<CorrelationModel> CorrelationModel::DefaultDistorted(
    const FrequencyPlan& plan, double pulse_width_s) {
  return WithHarmonics(plan, DefaultHarmonicTerms(plan), pulse_width_s);
}

StatusOr<CorrelationModel> CorrelationModel::Realistic(
    const FrequencyPlan& plan,
    double pulse_width_s,
    double driver_cutoff_hz,
    double skew_rms_s) {
  if (!std::isfinite(driver_cutoff_hz) || driver_cutoff_hz <= 0.0) {
    return InvalidArgument("driver cut-off " +
                           std::to_string(driver_cutoff_hz) +
                           " Hz must be positive and finite");
  }
  if (!std::isfinite(skew_rms_s) || skew_rms_s < 0.0) {
    return InvalidArgument("skew rms " + std::to_string(skew_rms_s) +
                           " s must be finite and >= 0");
  }
  StatusOr<CorrelationModel> model = DefaultDistorted(plan, pulse_width_s);
  if (!model.ok()) return model;
  // Uniform skew in [-sqrt(3), sqrt(3)] * rms from a fixed low-discrepancy
  // sequence (golden-ratio steps), so every build gives the same sensor.
  constexpr double kGoldenRatioFraction = 0.6180339887498949;
  for (int i = 0; i < plan.size(); ++i) {
    const double u = std::fmod(0.5 + kGoldenRatioFraction * (i + 1), 1.0);
    const double skew = (2.0 * u - 1.0) * std::sqrt(3.0) * skew_rms_s;
    const double w = kTwoPi * plan.frequency_hz(i);
    auto& c = model->coefficients_[i];
    for (std::size_t h = 1; h < c.size(); ++h) {
      const double f = static_cast<double>(h) * plan.frequency_hz(i);
      const Complex low_pass = 1.0 / Complex(1.0, f / driver_cutoff_hz);
      c[h] *= low_pass * std::polar(1.0, -static_cast<double>(h) * w * skew);
    }
  }
  model->kind_ = "realistic";
  return model;
}

StatusOr<CorrelationModel> CorrelationModel::FromHarmonicsCsv(
    const FrequencyPlan& plan, const std::string& path, double pulse_width_s) {
  StatusOr<std::vector<internal::CsvLine>> lines = internal::ReadCsvLines(path);
  if (!lines.ok()) return lines.status();
  if (lines->empty()) {
    return InvalidArgument("harmonics CSV '" + path + "' is empty");
  }
  const std::vector<std::string> expected = {
      "harmonic", "order", "amplitude", "phase_rad"};
  std::vector<HarmonicTerm> terms;
  for (std::size_t n = 0; n < lines->size(); ++n) {
    const internal::CsvLine& line = (*lines)[n];
    const std::string where =
        "harmonics CSV '" + path + "' line " + std::to_string(line.line_number);
    if (n == 0) {
      if (line.fields != expected) {
        return InvalidArgument(where +
                               ": header must be "
                               "'harmonic,order,amplitude,phase_rad'");
      }
      continue;
    }
    if (line.fields.size() != 4) {
      return InvalidArgument(where + ": has " +
                             std::to_string(line.fields.size()) +
                             " columns, expected 4 "
                             "(harmonic,order,amplitude,phase_rad)");
    }
    HarmonicTerm term;
    if (!internal::ParseInt(line.fields[0], &term.harmonic)) {
      return InvalidArgument(where +
                             ": column 'harmonic' is not an integer: '" +
                             line.fields[0] + "'");
    }
    if (!internal::ParseInt(line.fields[1], &term.order)) {
      return InvalidArgument(where + ": column 'order' is not an integer: '" +
                             line.fields[1] + "'");
    }
    if (!internal::ParseDouble(line.fields[2], &term.amplitude)) {
      return InvalidArgument(where + ": column 'amplitude' is not a number: '" +
                             line.fields[2] + "'");
    }
    if (!internal::ParseDouble(line.fields[3], &term.phase_rad)) {
      return InvalidArgument(where + ": column 'phase_rad' is not a number: '" +
                             line.fields[3] + "'");
    }
    terms.push_back(term);
  }
  StatusOr<CorrelationModel> model = WithHarmonics(plan, terms, pulse_width_s);
  if (!model.ok()) {
    return InvalidArgument("harmonics CSV '" + path +
                           "': " + model.status().message());
  }
  return model;
}

StatusOr<CorrelationModel> CorrelationModel::FromTable(
    const FrequencyPlan& plan,
    const std::vector<double>& delays_s,
    const std::vector<std::vector<double>>& values) {
  const int k = static_cast<int>(delays_s.size());
  if (k < kMinTableSamples) {
    return InvalidArgument("correlation table has " + std::to_string(k) +
                           " delays, at least " +
                           std::to_string(kMinTableSamples) + " are needed");
  }
  if (static_cast<int>(values.size()) != plan.size()) {
    return InvalidArgument("correlation table has " +
                           std::to_string(values.size()) +
                           " curves, the plan has " +
                           std::to_string(plan.size()) + " frequencies");
  }
  for (int i = 0; i < k; ++i) {
    if (!std::isfinite(delays_s[i])) {
      return InvalidArgument("correlation table delay " + std::to_string(i) +
                             " is not finite");
    }
    if (i > 0 && !(delays_s[i] > delays_s[i - 1])) {
      return InvalidArgument(
          "correlation table delays must be strictly increasing: delay " +
          std::to_string(i) + " (" + std::to_string(delays_s[i]) +
          " s) <= delay " + std::to_string(i - 1) + " (" +
          std::to_string(delays_s[i - 1]) + " s)");
    }
  }
  const double span = delays_s.back() - delays_s.front();
  int min_harmonic = plan.harmonic(0);
  for (int l : plan.harmonics()) min_harmonic = std::min(min_harmonic, l);
  const double longest_period = 1.0 / (min_harmonic * plan.base_frequency_hz());
  if (span < kMinTablePeriodCoverage * longest_period) {
    return InvalidArgument(
        "correlation table spans " + std::to_string(span * 1e9) +
        " ns, less than one period of the lowest frequency (" +
        std::to_string(longest_period * 1e9) + " ns)");
  }
  std::vector<std::vector<Complex>> coeffs(plan.size());
  double largest = 0.0;
  for (int i = 0; i < plan.size(); ++i) {
    if (static_cast<int>(values[i].size()) != k) {
      return InvalidArgument("correlation curve " + std::to_string(i) +
                             " (l = " + std::to_string(plan.harmonic(i)) +
                             ") has " + std::to_string(values[i].size()) +
                             " samples, expected " + std::to_string(k));
    }
    for (int s = 0; s < k; ++s) {
      if (!std::isfinite(values[i][s])) {
        return InvalidArgument(
            "correlation curve l = " + std::to_string(plan.harmonic(i)) +
            " is not finite at delay " + std::to_string(s));
      }
    }
    // Samples per period of this entry's fundamental sets the usable order.
    const double period = 1.0 / plan.frequency_hz(i);
    const double per_period = (k - 1) * period / span;
    const int order = std::clamp(
        static_cast<int>(per_period / 2.0) - 1, 1, kMaxHarmonicOrder);
    const double w = kTwoPi * plan.frequency_hz(i);
    Eigen::MatrixXd a(k, 2 * order + 1);
    Eigen::VectorXd b(k);
    for (int s = 0; s < k; ++s) {
      const double tau = delays_s[s];
      a(s, 0) = 1.0;
      for (int h = 1; h <= order; ++h) {
        a(s, 2 * h - 1) = std::cos(h * w * tau);
        a(s, 2 * h) = -std::sin(h * w * tau);
      }
      b(s) = values[i][s];
    }
    const Eigen::VectorXd x = a.colPivHouseholderQr().solve(b);
    coeffs[i].assign(order + 1, 0.0);
    coeffs[i][0] = x(0);
    for (int h = 1; h <= order; ++h) {
      coeffs[i][h] = Complex(x(2 * h - 1), x(2 * h));
    }
    largest = std::max(largest, std::abs(coeffs[i][1]));
  }
  if (!(largest > kMinTableFundamental)) {
    return InvalidArgument(
        "correlation table has no fundamental component (all curves flat)");
  }
  for (auto& entry : coeffs) {
    for (auto& v : entry) v /= largest;
  }
  return CorrelationModel(plan, "table", std::move(coeffs));
}

StatusOr<CorrelationModel> CorrelationModel::FromCsv(const FrequencyPlan& plan,
                                                     const std::string& path) {
  StatusOr<std::vector<internal::CsvLine>> lines = internal::ReadCsvLines(path);
  if (!lines.ok()) return lines.status();
  const std::size_t columns = static_cast<std::size_t>(plan.size()) + 1;
  std::vector<double> delays;
  std::vector<std::vector<double>> values(plan.size());
  for (std::size_t n = 0; n < lines->size(); ++n) {
    const internal::CsvLine& line = (*lines)[n];
    const std::string where = "correlation CSV '" + path + "' line " +
                              std::to_string(line.line_number);
    double first = 0.0;
    if (n == 0 && !internal::ParseDouble(line.fields[0], &first)) {
      // Header line: only its column count is checked.
      if (line.fields.size() != columns) {
        return InvalidArgument(where + ": header has " +
                               std::to_string(line.fields.size()) +
                               " columns, expected " + std::to_string(columns) +
                               " (delay_s and one per frequency)");
      }
      continue;
    }
    if (line.fields.size() != columns) {
      return InvalidArgument(
          where + ": has " + std::to_string(line.fields.size()) +
          " columns, expected " + std::to_string(columns) + " (delay_s + " +
          std::to_string(plan.size()) + " subpixel values)" +
          (line.fields.size() < columns ? " - missing columns" : ""));
    }
    std::vector<double> row(columns);
    for (std::size_t c = 0; c < columns; ++c) {
      if (!internal::ParseDouble(line.fields[c], &row[c]) ||
          !std::isfinite(row[c])) {
        return InvalidArgument(where + ": column " + std::to_string(c + 1) +
                               " is not a finite number: '" + line.fields[c] +
                               "'");
      }
    }
    if (!delays.empty() && !(row[0] > delays.back())) {
      return InvalidArgument(where + ": delays must be strictly increasing (" +
                             line.fields[0] + " s after " +
                             std::to_string(delays.back()) + " s)");
    }
    delays.push_back(row[0]);
    for (int i = 0; i < plan.size(); ++i) values[i].push_back(row[i + 1]);
  }
  StatusOr<CorrelationModel> model = FromTable(plan, delays, values);
  if (!model.ok()) {
    return InvalidArgument("correlation CSV '" + path +
                           "': " + model.status().message());
  }
  return model;
}

int CorrelationModel::max_order() const {
  int order = 0;
  for (const auto& c : coefficients_) {
    order = std::max(order, static_cast<int>(c.size()) - 1);
  }
  return order;
}

double CorrelationModel::Evaluate(int entry, double tau_s) const {
  const auto& c = coefficients_[entry];
  const double x = kTwoPi * plan_.frequency_hz(entry) * tau_s;
  double value = c[0].real();
  for (std::size_t h = 1; h < c.size(); ++h) {
    const double hx = static_cast<double>(h) * x;
    value += c[h].real() * std::cos(hx) - c[h].imag() * std::sin(hx);
  }
  return value;
}

Complex CorrelationModel::FourBucketResponse(int entry, double delay_s) const {
  const double quarter = 0.25 / plan_.frequency_hz(entry);
  // A_s - B_s = c(t - s T/4); X = (A_0 - B_0) + j (B_1 - A_1).
  return Complex(Evaluate(entry, delay_s), -Evaluate(entry, delay_s - quarter));
}

Complex CorrelationModel::FundamentalGain(int entry) const {
  return std::conj(coefficients_[entry][1]);
}

PhasorVector CorrelationModel::FundamentalGains() const {
  PhasorVector g(plan_.size());
  for (int i = 0; i < plan_.size(); ++i) g(i) = FundamentalGain(i);
  return g;
}

}  // namespace tof::sim
