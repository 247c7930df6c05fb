#pragma once
// A simulated camera for the client tools: a sensor-sim SensorModel looking
// at one static built-in scene, producing tof.v1.RawFrame messages (frame k
// differs from frame k+1 only by its temporal noise) and the scene's ground
// truth per macro-pixel.

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "tof/sim/builtin_scenes.h"
#include "tof/sim/scene.h"
#include "tof/sim/sensor_model.h"
#include "tof/status.h"
#include "tof/v1/reconstruction.pb.h"

namespace tof::client {

struct SimulationOptions {
  std::string scene = "two-bounce";  // a sim::BuiltinSceneNames() entry
  int rows = 128;                    // subpixel rows (multiple of 4)
  int cols = 128;                    // subpixel cols (multiple of 4)
  // Instrument response: "ideal" (pure cosines), "finite-pulse" (cosines
  // attenuated by the pulse), "distorted" (the default low-distortion
  // sensor: a few per cent of 2nd/3rd/5th harmonics, see sensor-sim),
  // "realistic" (distorted, plus the demodulation driver's low-pass and a
  // per-subpixel routing skew: the frequency-dependent IRF).
  std::string correlation = "distorted";
  double pulse_width_s = 5e-9;
  // Noise: "sensor" (shot, read, ambient, dark, FPN, 12-bit ADC: the
  // sensor-sim defaults) or "ideal" (none, electrons out).
  std::string noise = "sensor";
  // When finite, white Gaussian noise at this per-coefficient SNR (dB)
  // replaces the noise model (paper Fig. 13); else unused.
  double snr_db = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t seed = 1;           // temporal noise seed
  std::string layout = "four-tap";  // or "differential"
  // Samples on the wire: "float32", "uint16" (the sensor model's 12-bit
  // ADC codes as they are read out: half the bytes; needs --noise sensor
  // and the four-tap layout) or "int16" (the signed codes of the
  // differential readout: a quarter of four-tap float32's bytes; needs
  // --noise sensor and the differential layout).
  std::string sample_type = "float32";
  std::string sensor_id = "sim-sensor";
};

// Checks the options without building anything; errors name the flag
// (e.g. "--rows 130 is not a multiple of the tile height 4").
Status ValidateSimulationOptions(const SimulationOptions& options);

// The SensorModel the options describe (default plan and tile).
StatusOr<sim::SensorModel> MakeSensorModel(const SimulationOptions& options);

class SimulatedCamera final {
 public:
  static StatusOr<SimulatedCamera> Create(const SimulationOptions& options);

  const sim::SensorModel& sensor() const { return sensor_; }
  const sim::Scene& scene() const { return scene_; }
  const sim::GroundTruth& truth() const { return truth_; }
  const SimulationOptions& options() const { return options_; }

  // Renders frame `index` into `out` (frame_id = index, capture_time_ns =
  // index / frame_rate_hz in ns when frame_rate_hz > 0, else 0).
  Status RenderFrame(std::uint64_t index,
                     double frame_rate_hz,
                     tof::v1::RawFrame* out) const;

 private:
  SimulatedCamera(SimulationOptions options,
                  sim::SensorModel sensor,
                  sim::Scene scene,
                  sim::CleanFrame clean)
      : options_(std::move(options)),
        sensor_(std::move(sensor)),
        scene_(std::move(scene)),
        clean_(std::move(clean)),
        truth_(scene_.MakeGroundTruth()) {}
  SimulationOptions options_;
  sim::SensorModel sensor_;
  sim::Scene scene_;
  sim::CleanFrame clean_;
  sim::GroundTruth truth_;
};

}  // namespace tof::client
