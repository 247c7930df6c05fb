#pragma once
// The simulated sensor: geometry (SensorConfig), instrument response
// (CorrelationModel) and noise (NoiseConfig) turned into raw frames in the
// layout of tof/raw_frame.h.
//
// Rendering is two-stage so that streams of frames of one scene are cheap:
//   RenderClean(scene)          -> CleanFrame: expected electrons per tap,
//                                  FPN included, no temporal noise
//                                  (cost ~ scene size x paths or bins)
//   Finish(clean, frame_index)  -> float32 samples: shot/read noise (or the
//                                  target-SNR noise), saturation, ADC
//                                  (cost ~ 4 random numbers per subpixel)
// Render() does both. Everything is deterministic in (noise seed,
// fpn_seed, frame_index), independent of thread count.
//
// A noise-free frame (NoiseConfig::Ideal(), CorrelationModel::Ideal())
// decodes exactly (to float32 rounding) to
//   X_l = signal_electrons() * sum_k a_k exp(-j w_l t_k)
// per macro-pixel, i.e. ExpectedPhasorScale() * scene.IdealPhasors(plan).

#include <cstdint>
#include <memory>
#include <vector>

#include "tof/phasor_cube.h"
#include "tof/raw_frame.h"
#include "tof/sim/correlation_model.h"
#include "tof/sim/noise_model.h"
#include "tof/sim/scene.h"
#include "tof/sim/sensor_config.h"
#include "tof/status.h"
#include "tof/worker_pool.h"

namespace tof::sim {

// Expected electrons per tap, always four taps per subpixel in the order
// A_0 = m(0), B_0 = m(pi), A_1 = m(pi/2), B_1 = m(3pi/2):
//   electrons[(r * cols + c) * 4 + k].
// noise_sigma holds, in target-SNR mode, the per-macro-pixel sigma of the
// white noise in output units ([macro_row][macro_col]); empty otherwise.
struct CleanFrame {
  int rows = 0;
  int cols = 0;
  std::vector<float> electrons;
  std::vector<float> noise_sigma;
};

// A rendered frame that owns its samples.
struct Frame {
  int rows = 0;
  int cols = 0;
  SampleLayout layout = SampleLayout::kFourTap;
  std::vector<float> samples;  // rows * cols * SamplesPerSubpixel(layout)
  RawFrameView view() const { return {rows, cols, layout, samples}; }
};

class SensorModel final {
 public:
  // Validates all three parts and that the correlation's plan equals the
  // sensor's. Precomputes correlation tables and the FPN maps.
  static StatusOr<SensorModel> Create(SensorConfig config,
                                      CorrelationModel correlation,
                                      NoiseConfig noise);

  const SensorConfig& config() const { return *config_; }
  const CorrelationModel& correlation() const { return *correlation_; }
  const NoiseConfig& noise() const { return *noise_; }

  // Scale from scene amplitude to decoded phasor units for a noise-free
  // frame: signal_electrons() (kElectrons) or signal_electrons() /
  // adc gain (kAdcCodes). FPN gains are not included.
  double ExpectedPhasorScale() const;

  // Errors: the scene's size is not macro_rows() x macro_cols() of the
  // sensor (message gives both). `pool` may be null.
  StatusOr<CleanFrame> RenderClean(const Scene& scene,
                                   WorkerPool* pool = nullptr) const;
  // Writes rows * cols * samples_per_subpixel float32 samples into
  // `samples` (resized; no allocation when it already has that size).
  // Errors: `clean` has the wrong size.
  Status Finish(const CleanFrame& clean,
                std::uint64_t frame_index,
                std::vector<float>* samples,
                WorkerPool* pool = nullptr) const;
  StatusOr<Frame> Render(const Scene& scene,
                         std::uint64_t frame_index,
                         WorkerPool* pool = nullptr) const;

  // Per-tap fixed-pattern gain and offset (electrons), [subpixel][tap A, B];
  // all 1 and 0 when FPN is off.
  const std::vector<float>& fpn_gain() const { return *fpn_gain_; }
  const std::vector<float>& fpn_offset() const { return *fpn_offset_; }

 private:
  struct Tables;
  SensorModel() = default;
  // shared_ptr: the model is cheap to copy and immutable after Create.
  std::shared_ptr<const SensorConfig> config_;
  std::shared_ptr<const CorrelationModel> correlation_;
  std::shared_ptr<const NoiseConfig> noise_;
  std::shared_ptr<const Tables> tables_;
  std::shared_ptr<const std::vector<float>> fpn_gain_;
  std::shared_ptr<const std::vector<float>> fpn_offset_;
};

}  // namespace tof::sim
