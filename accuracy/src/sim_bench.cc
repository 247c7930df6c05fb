#include "tof/accuracy/sim_bench.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "tof/decode.h"
#include "tof/self_compensation.h"
#include "tof/sim/calibration_sweep.h"
#include "tof/sim/correlation_model.h"
#include "tof/sim/sensor_config.h"
#include "tof/units.h"

namespace tof::accuracy {
namespace {

// Side of the square sensor (macro-pixels) the calibration sweep runs on.
constexpr int kSweepMacroPixels = 4;

}  // namespace

StatusOr<SimBench> SimBench::Create(const SimBenchOptions& options) {
  if (options.sweep_steps < 16 || options.sweep_frames < 1) {
    return InvalidArgument(
        "sim bench: sweep_steps must be >= 16 and "
        "sweep_frames >= 1");
  }
  if (!(options.pdf_shape > 0 && options.pdf_scale_m > 0 &&
        options.pdf_max_depth_m > 0)) {
    return InvalidArgument(
        "sim bench: PDF shape, scale and support must be > 0");
  }
  const FrequencyPlan plan = FrequencyPlan::Default();
  const double pulse = sim::kDefaultPulseWidthS;
  auto correlation = options.harmonic_distortion
                         ? sim::CorrelationModel::DefaultDistorted(plan, pulse)
                         : sim::CorrelationModel::FinitePulse(plan, pulse);
  if (!correlation.ok()) return correlation.status();

  SimBench bench;
  bench.options_ = options;
  bench.correlation_ =
      std::make_shared<const sim::CorrelationModel>(std::move(*correlation));

  auto sweep_sensor = bench.SensorFor(kSweepMacroPixels, kSweepMacroPixels);
  if (!sweep_sensor.ok()) return sweep_sensor.status();
  bench.phasor_scale_ = sweep_sensor->ExpectedPhasorScale();
  sim::SweepOptions sweep_options;
  sweep_options.steps = options.sweep_steps;
  sweep_options.frames_per_step = options.sweep_frames;
  auto sweep = sim::SimulateSweep(*sweep_sensor, sweep_options);
  if (!sweep.ok()) return sweep.status();

  auto calibration = std::make_shared<CalibrationData>();
  calibration->id = options.harmonic_distortion ? "sim-distorted" : "sim-clean";
  calibration->version = 1;
  calibration->plan = plan;
  // IRF: the fundamental of each row of the sweep.
  const int n = plan.size();
  const int eta = static_cast<int>(sweep->delays_s.size());
  calibration->irf_gains = PhasorVector::Zero(n);
  for (int l = 0; l < n; ++l) {
    for (int k = 0; k < eta; ++k) {
      calibration->irf_gains(l) +=
          sweep->measured(l, k) *
          std::polar(1.0, plan.angular_frequency(l) * sweep->delays_s[k]);
    }
    calibration->irf_gains(l) /= eta;
  }
  auto c = BuildSelfCompensation(plan, sweep->measured, sweep->delays_s);
  if (!c.ok()) return c.status();
  calibration->compensation = std::move(*c);

  std::vector<double> pdf(eta, 0.0);
  for (int k = 0; k < eta; ++k) {
    const double d = DelayToDepth(sweep->delays_s[k]);
    if (d >= options.pdf_max_depth_m) continue;
    pdf[k] = std::pow(d, options.pdf_shape - 1.0) *
             std::exp(-d / options.pdf_scale_m);
  }
  auto pdf_c =
      BuildPdfSelfCompensation(plan, sweep->measured, sweep->delays_s, pdf);
  if (!pdf_c.ok()) return pdf_c.status();
  calibration->pdf_compensation = std::move(*pdf_c);
  for (int k = 0; k < eta; ++k) {
    calibration->depth_pdf_m.push_back(DelayToDepth(sweep->delays_s[k]));
  }
  calibration->depth_pdf = pdf;
  TOF_RETURN_IF_ERROR(ValidateCalibration(*calibration));
  bench.calibration_ = std::move(calibration);
  return bench;
}

StatusOr<sim::SensorModel> SimBench::SensorFor(int macro_rows,
                                               int macro_cols) const {
  sim::SensorConfig config;
  config.rows = macro_rows * config.tile.height();
  config.cols = macro_cols * config.tile.width();
  return sim::SensorModel::Create(config, *correlation_, options_.noise);
}

StatusOr<PhasorCube> SimBench::RenderScene(const sim::Scene& scene,
                                           std::uint64_t frame) const {
  auto sensor = SensorFor(scene.rows(), scene.cols());
  if (!sensor.ok()) return sensor.status();
  auto rendered = sensor->Render(scene, frame);
  if (!rendered.ok()) return rendered.status();
  return Decode(rendered->view(), sensor->config().tile, plan());
}

StatusOr<PhasorCube> SimBench::RenderPixels(
    const std::vector<std::vector<sim::ScenePath>>& pixels,
    std::uint64_t frame) const {
  if (pixels.empty()) return InvalidArgument("sim bench: no pixels to render");
  const int count = static_cast<int>(pixels.size());
  const int cols = std::min(count, kBenchColumns);
  const int rows = (count + cols - 1) / cols;
  int max_paths = 1;
  for (const auto& p : pixels) {
    max_paths = std::max(max_paths, static_cast<int>(p.size()));
  }
  auto scene = sim::Scene::Create("bench", rows, cols, max_paths);
  if (!scene.ok()) return scene.status();
  for (int i = 0; i < count; ++i) {
    TOF_RETURN_IF_ERROR(scene->SetPaths(i / cols, i % cols, pixels[i]));
  }
  return RenderScene(*scene, frame);
}

double SimBench::NoiseVariance(const PhasorCube& a, const PhasorCube& b) const {
  const PhasorVector& g = calibration_->irf_gains;
  double sum = 0.0;
  for (int i = 0; i < a.pixel_count(); ++i) {
    for (int l = 0; l < a.frequency_count(); ++l) {
      sum += std::norm(a.data(l, i) - b.data(l, i)) / std::norm(g(l));
    }
  }
  return 0.5 * sum /
         (static_cast<double>(a.pixel_count()) * a.frequency_count());
}

}  // namespace tof::accuracy
