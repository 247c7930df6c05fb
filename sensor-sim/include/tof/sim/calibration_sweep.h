#pragma once
// The lab procedure that measures Phi_l (paper sec. IV-A): one flat target of
// known amplitude, filling the sensor, is moved (or its return delayed)
// over a grid of delays; at every delay frames are rendered through the full
// sensor model (correlation, noise, ADC), decoded with tof::Decode and
// averaged over a region of macro-pixels and over frames. Column k of
// `measured` is the mean phasor at delays_s[k] divided by the target's
// amplitude: output units (electrons or ADC codes) per unit amplitude.
//
// The result feeds tof::BuildSelfCompensation(plan, measured, delays_s), so
// self-compensation is built from (simulated) measurements, not from the
// correlation model itself. With C from such a sweep, C * X of a frame is in
// units of scene amplitude (C maps `measured` to the ideal partial DFT).

#include <cstdint>
#include <vector>

#include "tof/phasor_cube.h"
#include "tof/sim/sensor_model.h"
#include "tof/status.h"
#include "tof/worker_pool.h"

namespace tof::sim {

struct SweepOptions {
  int steps = 201;
  double start_delay_s = 0.0;
  // Delay step; 0 = one period of f0 divided into `steps` (uniform, no
  // endpoint), i.e. 1.244 ns for 201 steps at 4 MHz.
  double step_s = 0.0;
  double target_amplitude = 1.0;
  int frames_per_step = 1;
  // Region averaged, in macro-pixels from the top-left: 0 = the whole sensor.
  int roi_macro_rows = 0;
  int roi_macro_cols = 0;
};

struct CalibrationSweep {
  std::vector<double> delays_s;  // eta
  PhasorMatrix measured;         // N x eta, plan order
};

// Errors: steps < 2, step negative or non-finite, delays reaching beyond
// 100 periods, amplitude not positive, frames_per_step < 1, ROI larger than
// the sensor; plus any render/decode error. `pool` may be null.
StatusOr<CalibrationSweep> SimulateSweep(const SensorModel& sensor,
                                         const SweepOptions& options,
                                         WorkerPool* pool = nullptr);

// The delays SimulateSweep uses for `options` on `sensor`'s f0.
std::vector<double> SweepDelays(const SensorConfig& config,
                                const SweepOptions& options);

}  // namespace tof::sim
