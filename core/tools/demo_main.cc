// tof-demo: synthesises a few multipath macro-pixels from the ideal model
// X_l = sum_k a_k exp(-j w_l t_k) (+ optional complex white noise) and prints
// the depths each method recovers next to the truth.

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "tof/baseline_estimator.h"
#include "tof/frequency_plan.h"
#include "tof/idft_estimator.h"
#include "tof/matrix_pencil.h"
#include "tof/units.h"

namespace {

struct Case {
  const char* label;
  std::vector<double> depth_m;
  std::vector<double> amplitude;
};

tof::PhasorVector Synthesize(const tof::FrequencyPlan& plan,
                             const Case& c,
                             double noise_sigma,
                             std::mt19937_64& rng) {
  std::normal_distribution<double> gauss(0.0, noise_sigma / std::sqrt(2.0));
  tof::PhasorVector x = tof::PhasorVector::Zero(plan.size());
  for (int l = 0; l < plan.size(); ++l) {
    for (std::size_t k = 0; k < c.depth_m.size(); ++k) {
      x[l] += c.amplitude[k] * std::polar(1.0,
                                          -plan.angular_frequency(l) *
                                              tof::DepthToDelay(c.depth_m[k]));
    }
    if (noise_sigma > 0) x[l] += tof::Complex(gauss(rng), gauss(rng));
  }
  return x;
}

std::string Format(const tof::PixelPaths& p) {
  std::string s;
  char buf[64];
  for (int k = 0; k < p.count; ++k) {
    std::snprintf(buf,
                  sizeof buf,
                  "%s%.3f m (a=%.3f)",
                  k ? ", " : "",
                  p.depth_m[k],
                  p.amplitude[k]);
    s += buf;
  }
  return s.empty() ? "-" : s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "tof-demo: recover per-path depths of a few synthetic multipath "
      "macro-pixels (16 frequencies, 4 MHz base) with the baseline, IDFT and "
      "matrix pencil methods, and print them next to the truth."};
  double snr_db = 40.0;
  double lambda = 1000.0;
  std::uint64_t seed = 1;
  app.add_option("--snr-db",
                 snr_db,
                 "SNR in dB: strongest path's |a|^2 over the complex noise "
                 "variance per coefficient; 'inf' for noise-free")
      ->capture_default_str();
  app.add_option("--lambda", lambda, "IDFT super-resolution factor")
      ->capture_default_str();
  app.add_option("--seed", seed, "noise seed")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const tof::FrequencyPlan plan = tof::FrequencyPlan::Default();
  auto baseline = tof::MakeBaselineEstimator(plan);
  auto idft = tof::MakeIdftEstimator(plan, {.lambda = lambda});
  auto pencil = tof::MakeMatrixPencilEstimator(plan);
  for (auto* e : {&baseline, &idft, &pencil}) {
    if (!e->ok()) {
      std::fprintf(stderr, "error: %s\n", e->status().ToString().c_str());
      return 1;
    }
  }
  const std::vector<Case> cases = {
      {"one path (Fig. 6 left)", {11.4}, {1.0}},
      {"two paths (Fig. 6 right)", {3.25, 7.5}, {1.0, 0.5}},
      {"two paths, a2 = a1/4", {1.0, 6.0}, {1.0, 0.25}},
      {"three paths 1/4, 1/16", {1.0, 4.0, 9.0}, {1.0, 0.25, 0.0625}},
      {"near the range end", {0.2, 36.9}, {1.0, 0.5}},
  };
  const double sigma =
      std::isfinite(snr_db) ? std::pow(10.0, -snr_db / 20.0) : 0.0;
  std::mt19937_64 rng(seed);
  std::printf("16 frequencies, f0 = 4 MHz, range %.2f m, SNR %.1f dB\n\n",
              plan.unambiguous_range_m(),
              snr_db);
  for (const Case& c : cases) {
    const tof::PhasorVector x = Synthesize(plan, c, sigma, rng);
    const int p = static_cast<int>(c.depth_m.size());
    tof::PixelPaths truth;
    truth.count = p;
    for (int k = 0; k < p; ++k) {
      truth.depth_m[k] = c.depth_m[k];
      truth.amplitude[k] = c.amplitude[k];
    }
    std::printf("%s\n  truth          %s\n", c.label, Format(truth).c_str());
    const std::pair<const char*, const tof::Estimator*> methods[] = {
        {"baseline", baseline->get()},
        {"idft", idft->get()},
        {"matrix pencil", pencil->get()}};
    for (const auto& [name, estimator] : methods) {
      tof::PixelPaths out;
      const int paths = std::min(p, estimator->max_supported_paths());
      tof::Status s = estimator->Estimate(x, paths, &out);
      std::printf("  %-14s %s\n",
                  name,
                  s.ok() ? Format(out).c_str() : s.ToString().c_str());
    }
    std::printf("\n");
  }
  return 0;
}
