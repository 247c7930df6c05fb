#pragma once
// Flags and helpers shared by the tof-sim subcommands: the sensor flag group,
// the sensor it describes, the sim.json writer and the output directory.

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "tof/sim/sensor_model.h"
#include "tof/status.h"
#include "tof/units.h"

namespace tof::sim::cli {

// Process exit codes of tof-sim (CLI11 parse errors keep CLI11's codes).
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // bad flags or files, or a failed run

// The sensor, its correlation model and its noise, as given on the command
// line. Defaults are the ones `tof-sim <subcommand> --help` shows.
struct SensorFlags {
  int rows = sim::kDefaultSensorRows;
  int cols = sim::kDefaultSensorCols;
  double base_frequency_hz = tof::kDefaultBaseFrequencyHz;
  int frequencies = 16;
  int tile_height = 4;
  int tile_width = 4;
  double exposure_s = sim::kDefaultExposureS;
  double pulse_width_s = sim::kDefaultPulseWidthS;
  double signal_rate_e_per_s = sim::kDefaultSignalRateEPerS;
  std::string layout = "four-tap";
  std::string correlation = "distorted";
  std::string harmonics_csv;
  std::string correlation_csv;
  // Noise.
  bool ideal = false;
  bool no_shot_noise = false;
  double read_noise_e = 5.0;
  double ambient_rate_e_per_s = 4.0e7;
  double dark_rate_e_per_s = 2.0e6;
  double full_well_e = 100000.0;
  double prnu = 0.01;
  double dsnu_e = 10.0;
  std::string units = "adc";
  int adc_bits = 12;
  double adc_gain_e_per_code = 0.0;
  double snr_db = std::nan("");
  std::uint64_t seed = 1;
  std::uint64_t fpn_seed = 7;
  unsigned threads = 0;  // 0 = all cores
};

// --rows --cols --base-frequency-hz --frequencies --tile-height --tile-width
// --exposure-s --pulse-width-s --signal-rate-e-per-s --layout --correlation
// --harmonics-csv --correlation-csv --ideal --no-shot-noise --read-noise-e
// --ambient-rate-e-per-s --dark-rate-e-per-s --full-well-e --prnu --dsnu-e
// --units --adc-bits --adc-gain-e-per-code --snr-db --seed --fpn-seed
// --threads on `app`, bound to *f (which must outlive the parse).
void AddSensorFlags(CLI::App* app, SensorFlags* f);

// The sensor model `f` describes, or InvalidArgument when a value is unknown
// or the values are inconsistent.
StatusOr<sim::SensorModel> MakeSensor(const SensorFlags& f);

// A tiny JSON writer for the metadata file (flat values only, keys in the
// order added; non-finite numbers become null).
class JsonObject {
 public:
  void Add(const std::string& key, const std::string& value);
  void Add(const std::string& key, double value);
  void Add(const std::string& key, const std::vector<int>& values);
  // `json` is written as is.
  void Raw(const std::string& key, const std::string& json);
  std::string str() const;

 private:
  std::string body_;
};

// The sensor, correlation and noise settings of `sensor` as sim.json keys.
void AddSensorMetadata(const sim::SensorModel& sensor, JsonObject* json);

// Writes `text` to `path` (replacing it).
Status WriteText(const std::string& path, const std::string& text);

// Creates `dir` and its parents when missing.
Status MakeOutDir(const std::string& dir);

// kExitOk, or prints "tof-sim: error: <status>" on stderr and returns
// kExitFailure.
int ExitCodeOrPrint(const Status& status);

}  // namespace tof::sim::cli
