// tof-sim sweep: a simulated calibration sweep (the delays and the measured
// phasors per frequency, .npy) and sim.json, for self-compensation.

#include <CLI/CLI.hpp>
#include <complex>
#include <cstddef>
#include <cstdint>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "tof/io/npy.h"
#include "tof/sim/calibration_sweep.h"
#include "tof/sim/sensor_model.h"
#include "tof/worker_pool.h"

namespace tof::sim::cli {
namespace {

struct SweepFlags {
  sim::SweepOptions options;
  std::string out_dir = "tof-sim-sweep";
};

Status RunSweep(const SensorFlags& sensor_flags, const SweepFlags& f) {
  StatusOr<sim::SensorModel> sensor = MakeSensor(sensor_flags);
  if (!sensor.ok()) return sensor.status();
  TOF_RETURN_IF_ERROR(MakeOutDir(f.out_dir));
  tof::WorkerPool pool(sensor_flags.threads);
  std::cerr << "tof-sim: sweeping " << f.options.steps << " delays...\n";
  StatusOr<sim::CalibrationSweep> sweep =
      sim::SimulateSweep(*sensor, f.options, &pool);
  if (!sweep.ok()) return sweep.status();
  const std::string dir = f.out_dir + "/";
  const std::int64_t n = sweep->measured.rows(), eta = sweep->measured.cols();
  const std::vector<std::int64_t> delay_shape = {eta};
  TOF_RETURN_IF_ERROR(io::WriteNpyFloat64(
      dir + "sweep_delays_s.npy", delay_shape, sweep->delays_s));
  // Row-major [N][eta] from Eigen's column-major storage.
  std::vector<std::complex<double>> measured(static_cast<std::size_t>(n * eta));
  for (std::int64_t i = 0; i < n; ++i) {
    for (std::int64_t k = 0; k < eta; ++k) {
      measured[i * eta + k] = sweep->measured(i, k);
    }
  }
  const std::vector<std::int64_t> measured_shape = {n, eta};
  TOF_RETURN_IF_ERROR(io::WriteNpyComplex128(
      dir + "sweep_measured.npy", measured_shape, measured));
  JsonObject json;
  json.Add("kind", "sweep");
  json.Add("steps", static_cast<double>(eta));
  json.Add("target_amplitude", f.options.target_amplitude);
  json.Add("frames_per_step", f.options.frames_per_step);
  json.Add("delays_file", "sweep_delays_s.npy");
  json.Add("measured_file", "sweep_measured.npy");
  json.Add("measured_units", "output units per unit target amplitude");
  AddSensorMetadata(*sensor, &json);
  TOF_RETURN_IF_ERROR(WriteText(dir + "sim.json", json.str()));
  std::cerr << "tof-sim: wrote sweep of " << eta << " delays x " << n
            << " frequencies to " << f.out_dir << "\n";
  return Status::Ok();
}

}  // namespace

void AddSweepCommand(CLI::App* app, int* exit_code) {
  auto sensor = std::make_shared<SensorFlags>();
  auto sweep = std::make_shared<SweepFlags>();
  CLI::App* cmd = app->add_subcommand("sweep", "Make a calibration sweep");
  AddSensorFlags(cmd, sensor.get());
  cmd->add_option("--steps", sweep->options.steps, "Delays in the sweep")
      ->capture_default_str();
  cmd->add_option("--step-s",
                  sweep->options.step_s,
                  "Delay step, s (0 = one period / steps)")
      ->capture_default_str();
  cmd->add_option(
         "--start-delay-s", sweep->options.start_delay_s, "First delay, s")
      ->capture_default_str();
  cmd->add_option("--target-amplitude",
                  sweep->options.target_amplitude,
                  "Target amplitude (1 = reference)")
      ->capture_default_str();
  cmd->add_option("--frames-per-step",
                  sweep->options.frames_per_step,
                  "Frames averaged per delay")
      ->capture_default_str();
  cmd->add_option("--roi-rows",
                  sweep->options.roi_macro_rows,
                  "Macro-pixel rows averaged (0 = all)")
      ->capture_default_str();
  cmd->add_option("--roi-cols",
                  sweep->options.roi_macro_cols,
                  "Macro-pixel columns averaged (0 = all)")
      ->capture_default_str();
  cmd->add_option("--out-dir", sweep->out_dir, "Output directory")
      ->capture_default_str();
  cmd->callback(
      [=] { *exit_code = ExitCodeOrPrint(RunSweep(*sensor, *sweep)); });
}

}  // namespace tof::sim::cli
