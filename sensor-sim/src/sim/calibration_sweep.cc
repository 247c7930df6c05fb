#include "tof/sim/calibration_sweep.h"

#include <cmath>

#include "tof/decode.h"
#include "tof/units.h"

namespace tof::sim {
namespace {

// Sweeps longer than this many periods are refused (a typo, not a sweep).
constexpr double kMaxSweepPeriods = 100.0;

}  // namespace

std::vector<double> SweepDelays(const SensorConfig& config,
                                const SweepOptions& options) {
  const double step = options.step_s > 0.0
                          ? options.step_s
                          : config.period_s() / std::max(options.steps, 1);
  std::vector<double> delays(std::max(options.steps, 0));
  for (int k = 0; k < options.steps; ++k) {
    delays[k] = options.start_delay_s + k * step;
  }
  return delays;
}

StatusOr<CalibrationSweep> SimulateSweep(const SensorModel& sensor,
                                         const SweepOptions& options,
                                         WorkerPool* pool) {
  const SensorConfig& cfg = sensor.config();
  if (options.steps < 2) {
    return InvalidArgument("sweep needs at least 2 steps, got " +
                           std::to_string(options.steps));
  }
  if (!std::isfinite(options.step_s) || options.step_s < 0.0) {
    return InvalidArgument("sweep step " + std::to_string(options.step_s) +
                           " s must be finite and >= 0 (0 = one period)");
  }
  if (!std::isfinite(options.start_delay_s) || options.start_delay_s < 0.0) {
    return InvalidArgument("sweep start delay must be finite and >= 0");
  }
  if (!std::isfinite(options.target_amplitude) ||
      options.target_amplitude <= 0.0) {
    return InvalidArgument("sweep target amplitude " +
                           std::to_string(options.target_amplitude) +
                           " must be positive");
  }
  if (options.frames_per_step < 1) {
    return InvalidArgument("frames_per_step must be >= 1");
  }
  const int roi_rows =
      options.roi_macro_rows > 0 ? options.roi_macro_rows : cfg.macro_rows();
  const int roi_cols =
      options.roi_macro_cols > 0 ? options.roi_macro_cols : cfg.macro_cols();
  if (roi_rows > cfg.macro_rows() || roi_cols > cfg.macro_cols() ||
      options.roi_macro_rows < 0 || options.roi_macro_cols < 0) {
    return InvalidArgument("sweep ROI " + std::to_string(roi_rows) + "x" +
                           std::to_string(roi_cols) +
                           " macro-pixels exceeds the sensor's " +
                           std::to_string(cfg.macro_rows()) + "x" +
                           std::to_string(cfg.macro_cols()));
  }
  CalibrationSweep sweep;
  sweep.delays_s = SweepDelays(cfg, options);
  if (sweep.delays_s.back() > kMaxSweepPeriods * cfg.period_s()) {
    return InvalidArgument("sweep reaches " +
                           std::to_string(sweep.delays_s.back()) +
                           " s, more than 100 periods");
  }
  const int n = cfg.plan.size();
  sweep.measured = PhasorMatrix::Zero(n, options.steps);
  StatusOr<Scene> scene =
      Scene::Create("sweep", cfg.macro_rows(), cfg.macro_cols(), 1);
  if (!scene.ok()) return scene.status();
  std::vector<float> samples;
  std::uint64_t frame_index = 0;
  for (int k = 0; k < options.steps; ++k) {
    const ScenePath target{DelayToDepth(sweep.delays_s[k]),
                           options.target_amplitude};
    for (int r = 0; r < cfg.macro_rows(); ++r) {
      for (int c = 0; c < cfg.macro_cols(); ++c) {
        TOF_RETURN_IF_ERROR(scene->SetPaths(r, c, {&target, 1}));
      }
    }
    StatusOr<CleanFrame> clean = sensor.RenderClean(*scene, pool);
    if (!clean.ok()) return clean.status();
    PhasorVector sum = PhasorVector::Zero(n);
    for (int f = 0; f < options.frames_per_step; ++f) {
      TOF_RETURN_IF_ERROR(sensor.Finish(*clean, frame_index++, &samples, pool));
      const RawFrameView view{cfg.rows, cfg.cols, cfg.layout, samples};
      StatusOr<PhasorCube> cube = Decode(view, cfg.tile, cfg.plan);
      if (!cube.ok()) return cube.status();
      for (int r = 0; r < roi_rows; ++r) {
        for (int c = 0; c < roi_cols; ++c) sum += cube->pixel(r, c);
      }
    }
    sweep.measured.col(k) =
        sum / (static_cast<double>(options.frames_per_step) * roi_rows *
               roi_cols * options.target_amplitude);
  }
  return sweep;
}

}  // namespace tof::sim
