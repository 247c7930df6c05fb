// Flags and helpers shared by the tof-sim subcommands.

#include "cli_common.h"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <system_error>

namespace tof::sim::cli {

void AddSensorFlags(CLI::App* app, SensorFlags* f) {
  app->add_option(
         "--rows", f->rows, "Subpixel rows (multiple of the tile height)")
      ->capture_default_str();
  app->add_option(
         "--cols", f->cols, "Subpixel columns (multiple of the tile width)")
      ->capture_default_str();
  app->add_option("--base-frequency-hz",
                  f->base_frequency_hz,
                  "Base modulation frequency f0, Hz")
      ->capture_default_str();
  app->add_option("--frequencies",
                  f->frequencies,
                  "Harmonics l = 1..N demodulated (N = tile height x width)")
      ->capture_default_str();
  app->add_option("--tile-height", f->tile_height, "Macro-pixel tile height")
      ->capture_default_str();
  app->add_option("--tile-width", f->tile_width, "Macro-pixel tile width")
      ->capture_default_str();
  app->add_option("--exposure-s", f->exposure_s, "Exposure per subframe, s")
      ->capture_default_str();
  app->add_option("--pulse-width-s",
                  f->pulse_width_s,
                  "Illumination pulse width, s (0 = Dirac)")
      ->capture_default_str();
  app->add_option("--signal-rate-e-per-s",
                  f->signal_rate_e_per_s,
                  "Photo-electrons per second for a path of amplitude 1")
      ->capture_default_str();
  app->add_option(
         "--layout", f->layout, "Output samples: four-tap | differential")
      ->capture_default_str();
  app->add_option("--correlation",
                  f->correlation,
                  "Correlation model: ideal (pure cosine) | finite-pulse | "
                  "distorted (finite pulse + default 2nd/3rd/5th harmonics) | "
                  "realistic (distorted + driver low-pass and skew: the IRF)")
      ->capture_default_str();
  app->add_option("--harmonics-csv",
                  f->harmonics_csv,
                  "CSV harmonic,order,amplitude,phase_rad of extra harmonics "
                  "(replaces --correlation; the finite pulse still applies)");
  app->add_option("--correlation-csv",
                  f->correlation_csv,
                  "CSV delay_s,c_1..c_N of tabulated (measured) correlation "
                  "curves (replaces --correlation)");
  app->add_flag("--ideal",
                f->ideal,
                "Noise-free sensor: no shot/read noise, no ambient/dark, no "
                "FPN, no clipping, output in electrons");
  app->add_flag(
      "--no-shot-noise", f->no_shot_noise, "Disable photon shot noise");
  app->add_option("--read-noise-e", f->read_noise_e, "Read noise rms, e-")
      ->capture_default_str();
  app->add_option("--ambient-rate-e-per-s",
                  f->ambient_rate_e_per_s,
                  "Ambient light, e-/s per subpixel (split over both taps)")
      ->capture_default_str();
  app->add_option("--dark-rate-e-per-s",
                  f->dark_rate_e_per_s,
                  "Dark signal, e-/s per tap")
      ->capture_default_str();
  app->add_option("--full-well-e",
                  f->full_well_e,
                  "Full-well capacity per tap, e- (0 = no clipping)")
      ->capture_default_str();
  app->add_option(
         "--prnu", f->prnu, "Per-tap gain fixed-pattern noise, relative rms")
      ->capture_default_str();
  app->add_option(
         "--dsnu-e", f->dsnu_e, "Per-tap offset fixed-pattern noise, e- rms")
      ->capture_default_str();
  app->add_option("--units", f->units, "Output units: adc | electrons")
      ->capture_default_str();
  app->add_option("--adc-bits", f->adc_bits, "ADC resolution, bits")
      ->capture_default_str();
  app->add_option("--adc-gain-e-per-code",
                  f->adc_gain_e_per_code,
                  "ADC gain, e- per code (0 = full well / (2^bits - 1))")
      ->capture_default_str();
  app->add_option(
      "--snr-db",
      f->snr_db,
      "Target per-coefficient SNR, dB: replaces shot and read noise "
      "with white Gaussian noise (NaN/absent = off)");
  app->add_option("--seed", f->seed, "Temporal noise seed")
      ->capture_default_str();
  app->add_option("--fpn-seed", f->fpn_seed, "Fixed-pattern noise seed")
      ->capture_default_str();
  app->add_option("--threads", f->threads, "Worker threads (0 = all cores)")
      ->capture_default_str();
}

StatusOr<sim::SensorModel> MakeSensor(const SensorFlags& f) {
  StatusOr<tof::FrequencyPlan> plan =
      tof::FrequencyPlan::FirstHarmonics(f.frequencies, f.base_frequency_hz);
  if (!plan.ok()) return plan.status();
  StatusOr<tof::MosaicTile> tile =
      tof::MosaicTile::ForPlan(*plan, f.tile_height, f.tile_width);
  if (!tile.ok()) return tile.status();
  StatusOr<tof::SampleLayout> layout = sim::ParseLayout(f.layout);
  if (!layout.ok()) return layout.status();
  sim::SensorConfig config;
  config.rows = f.rows;
  config.cols = f.cols;
  config.plan = *plan;
  config.tile = *tile;
  config.exposure_s = f.exposure_s;
  config.pulse_width_s = f.pulse_width_s;
  config.signal_rate_e_per_s = f.signal_rate_e_per_s;
  config.layout = *layout;
  TOF_RETURN_IF_ERROR(config.Validate());

  StatusOr<sim::CorrelationModel> correlation = tof::InvalidArgument("unset");
  if (!f.harmonics_csv.empty() && !f.correlation_csv.empty()) {
    return tof::InvalidArgument(
        "--harmonics-csv and --correlation-csv are mutually exclusive");
  }
  if (!f.harmonics_csv.empty()) {
    correlation = sim::CorrelationModel::FromHarmonicsCsv(
        *plan, f.harmonics_csv, f.pulse_width_s);
  } else if (!f.correlation_csv.empty()) {
    correlation = sim::CorrelationModel::FromCsv(*plan, f.correlation_csv);
  } else if (f.correlation == "ideal") {
    correlation = sim::CorrelationModel::Ideal(*plan);
  } else if (f.correlation == "finite-pulse") {
    correlation = sim::CorrelationModel::FinitePulse(*plan, f.pulse_width_s);
  } else if (f.correlation == "realistic") {
    correlation = sim::CorrelationModel::Realistic(*plan, f.pulse_width_s);
  } else if (f.correlation == "distorted") {
    correlation =
        sim::CorrelationModel::DefaultDistorted(*plan, f.pulse_width_s);
  } else {
    return tof::InvalidArgument(
        "unknown --correlation '" + f.correlation +
        "' (known: ideal, finite-pulse, distorted, realistic)");
  }
  if (!correlation.ok()) return correlation.status();

  sim::NoiseConfig noise;
  if (f.ideal) {
    noise = sim::NoiseConfig::Ideal();
  } else {
    noise.shot_noise = !f.no_shot_noise;
    noise.read_noise_electrons = f.read_noise_e;
    noise.ambient_rate_e_per_s = f.ambient_rate_e_per_s;
    noise.dark_rate_e_per_s = f.dark_rate_e_per_s;
    noise.full_well_electrons = f.full_well_e;
    noise.prnu_sigma = f.prnu;
    noise.dsnu_sigma_electrons = f.dsnu_e;
    if (f.units == "adc") {
      noise.output_units = sim::OutputUnits::kAdcCodes;
    } else if (f.units == "electrons") {
      noise.output_units = sim::OutputUnits::kElectrons;
    } else {
      return tof::InvalidArgument("unknown --units '" + f.units +
                                  "' (known: adc, electrons)");
    }
    noise.adc_bits = f.adc_bits;
    noise.adc_gain_e_per_code = f.adc_gain_e_per_code;
  }
  noise.target_snr_db = f.snr_db;
  noise.seed = f.seed;
  noise.fpn_seed = f.fpn_seed;
  return sim::SensorModel::Create(config, *correlation, noise);
}

void JsonObject::Add(const std::string& key, const std::string& value) {
  std::string escaped;
  for (char ch : value) {
    if (ch == '"' || ch == '\\') escaped += '\\';
    escaped += ch;
  }
  Raw(key, "\"" + escaped + "\"");
}

void JsonObject::Add(const std::string& key, double value) {
  std::ostringstream out;
  out.precision(17);
  if (std::isfinite(value)) {
    out << value;
  } else {
    out << "null";
  }
  Raw(key, out.str());
}

void JsonObject::Add(const std::string& key, const std::vector<int>& values) {
  std::string s = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    s += (i ? ", " : "") + std::to_string(values[i]);
  }
  Raw(key, s + "]");
}

void JsonObject::Raw(const std::string& key, const std::string& json) {
  body_ += (body_.empty() ? "  \"" : ",\n  \"") + key + "\": " + json;
}

std::string JsonObject::str() const { return "{\n" + body_ + "\n}\n"; }

void AddSensorMetadata(const sim::SensorModel& sensor, JsonObject* json) {
  const sim::SensorConfig& c = sensor.config();
  const sim::NoiseConfig& n = sensor.noise();
  json->Add("rows", c.rows);
  json->Add("cols", c.cols);
  json->Add("macro_rows", c.macro_rows());
  json->Add("macro_cols", c.macro_cols());
  json->Add("base_frequency_hz", c.base_frequency_hz());
  json->Add("harmonics", c.plan.harmonics());
  json->Add("tile_height", c.tile.height());
  json->Add("tile_width", c.tile.width());
  json->Add("tile_harmonics", c.tile.harmonics());
  json->Add("layout", sim::LayoutName(c.layout));
  json->Add("samples_per_subpixel", c.samples_per_subpixel());
  json->Add("exposure_s", c.exposure_s);
  json->Add("pulse_width_s", c.pulse_width_s);
  json->Add("signal_electrons_per_unit_amplitude", c.signal_electrons());
  json->Add("correlation", sensor.correlation().kind());
  json->Add("units",
            n.output_units == sim::OutputUnits::kAdcCodes ? "adc_codes"
                                                          : "electrons");
  json->Add("adc_bits", n.adc_bits);
  json->Add("adc_gain_e_per_code",
            n.output_units == sim::OutputUnits::kAdcCodes ? n.EffectiveAdcGain()
                                                          : 1.0);
  json->Add("phasor_scale_per_unit_amplitude", sensor.ExpectedPhasorScale());
  json->Add("shot_noise", n.shot_noise ? 1.0 : 0.0);
  json->Add("read_noise_electrons", n.read_noise_electrons);
  json->Add("ambient_rate_e_per_s", n.ambient_rate_e_per_s);
  json->Add("dark_rate_e_per_s", n.dark_rate_e_per_s);
  json->Add("full_well_electrons", n.full_well_electrons);
  json->Add("prnu_sigma", n.prnu_sigma);
  json->Add("dsnu_sigma_electrons", n.dsnu_sigma_electrons);
  json->Add("target_snr_db", n.target_snr_db);
  json->Add("seed", static_cast<double>(n.seed));
  json->Add("fpn_seed", static_cast<double>(n.fpn_seed));
}

Status WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
  out.close();
  if (!out) return tof::InvalidArgument("cannot write '" + path + "'");
  return Status::Ok();
}

Status MakeOutDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    return tof::InvalidArgument("cannot create output directory '" + dir +
                                "': " + ec.message());
  }
  return Status::Ok();
}

int ExitCodeOrPrint(const Status& status) {
  if (status.ok()) return kExitOk;
  std::cerr << "tof-sim: error: " << status.ToString() << "\n";
  return kExitFailure;
}

}  // namespace tof::sim::cli
