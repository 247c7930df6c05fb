#pragma once
// The simulated lab bench for the accuracy experiments: a sensor (tof_sim:
// the default harmonic-distortion correlation with the 5 ns pulse, the
// default shot/read/ADC noise), its calibration measured the way a lab would
// (a sweep of a flat unit target over one period, sec. IV-A), and a way to
// render arbitrary per-pixel path lists into decoded phasor cubes.
//
// Calibration built from the sweep (tof::CalibrationData):
//   irf_gains        the fundamental of each frequency's sweep response,
//                    g_l = mean_k Phi_l(l, k) exp(+j w_l t_k) (harmonics
//                    average out over a uniform full-period sweep);
//   compensation     eq. 19 from the sweep;
//   pdf_compensation eq. 21 with a stand-in depth PDF (the paper's comes
//                    from the iToF2dToF histogram, which is not shipped): a
//                    gamma density of shape 2 and scale 2.5 m (mode 2.5 m,
//                    mean 5 m), restricted to [0, 18.75 m) as in sec. V-E.
// After the IRF division or either compensation, coefficients are in units
// of scene amplitude (a = 1 is the reference target).

#include <cstdint>
#include <memory>
#include <vector>

#include "tof/calibration.h"
#include "tof/phasor_cube.h"
#include "tof/sim/noise_model.h"
#include "tof/sim/scene.h"
#include "tof/sim/sensor_model.h"
#include "tof/status.h"

namespace tof::accuracy {

// Macro-pixel columns of the scenes RenderPixels lays pixels out on.
inline constexpr int kBenchColumns = 50;

struct SimBenchOptions {
  bool harmonic_distortion = true;  // false: finite pulse only (clean sines)
  sim::NoiseConfig noise;           // realistic defaults of tof_sim
  int sweep_steps = 201;            // 1.244 ns steps at 4 MHz, as the paper
  int sweep_frames = 8;             // frames averaged per sweep step
  double pdf_shape = 2.0;           // gamma shape of the stand-in PDF
  double pdf_scale_m = 2.5;         // gamma scale, m
  double pdf_max_depth_m = 18.75;   // PDF support ends here (sec. V-E)
};

class SimBench final {
 public:
  static StatusOr<SimBench> Create(const SimBenchOptions& options);

  const SimBenchOptions& options() const { return options_; }
  const FrequencyPlan& plan() const { return calibration_->plan; }
  std::shared_ptr<const CalibrationData> calibration() const {
    return calibration_;
  }
  // Decoded-phasor units per unit scene amplitude (electrons or ADC codes).
  double phasor_scale() const { return phasor_scale_; }

  // Renders one frame (index `frame` selects the noise realisation) of a
  // scene whose macro-pixel i has the paths pixels[i] (row-major over a
  // layout of kBenchColumns macro columns; missing pixels at the end are
  // black), and decodes it (raw output units, plan order).
  StatusOr<PhasorCube> RenderPixels(
      const std::vector<std::vector<sim::ScenePath>>& pixels,
      std::uint64_t frame) const;
  // Same for a prepared scene (built-in or transient).
  StatusOr<PhasorCube> RenderScene(const sim::Scene& scene,
                                   std::uint64_t frame) const;

  // White-noise variance per coefficient in scene-amplitude units (after the
  // IRF division), from two renders of the same scene with different noise:
  // mean_l,pixels |X_a - X_b|^2 / 2 / |g_l|^2. For the CRLB columns.
  double NoiseVariance(const PhasorCube& a, const PhasorCube& b) const;

 private:
  SimBench() = default;
  StatusOr<sim::SensorModel> SensorFor(int macro_rows, int macro_cols) const;
  SimBenchOptions options_;
  std::shared_ptr<const CalibrationData> calibration_;
  std::shared_ptr<const sim::CorrelationModel> correlation_;
  double phasor_scale_ = 1.0;
};

}  // namespace tof::accuracy
