// tof-sim: makes raw frames of a simulated single-shot multifrequency iToF
// sensor with their ground truth (render), or a simulated calibration sweep
// (sweep). Run `tof-sim --help`, `tof-sim render --help`, `tof-sim sweep
// --help` for every option and its default.

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "tof/io/npy.h"
#include "tof/io/png.h"
#include "tof/sim/builtin_scenes.h"
#include "tof/sim/calibration_sweep.h"
#include "tof/sim/sensor_model.h"
#include "tof/units.h"
#include "tof/worker_pool.h"

namespace {

using tof::Status;
using tof::StatusOr;
namespace sim = tof::sim;
namespace io = tof::io;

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
  unsigned threads = 0;
};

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

// A tiny JSON writer for the metadata file (flat values only).
class JsonObject {
 public:
  void Add(const std::string& key, const std::string& value) {
    std::string escaped;
    for (char ch : value) {
      if (ch == '"' || ch == '\\') escaped += '\\';
      escaped += ch;
    }
    Raw(key, "\"" + escaped + "\"");
  }
  void Add(const std::string& key, double value) {
    std::ostringstream out;
    out.precision(17);
    if (std::isfinite(value)) {
      out << value;
    } else {
      out << "null";
    }
    Raw(key, out.str());
  }
  void Add(const std::string& key, const std::vector<int>& values) {
    std::string s = "[";
    for (std::size_t i = 0; i < values.size(); ++i) {
      s += (i ? ", " : "") + std::to_string(values[i]);
    }
    Raw(key, s + "]");
  }
  void Raw(const std::string& key, const std::string& json) {
    body_ += (body_.empty() ? "  \"" : ",\n  \"") + key + "\": " + json;
  }
  std::string str() const { return "{\n" + body_ + "\n}\n"; }

 private:
  std::string body_;
};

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

struct RenderFlags {
  std::string scene = "two-bounce";
  std::string transient_npy;
  double bin_width_s = 33.33e-12;
  double transient_start_s = 0.0;
  double transient_scale = 1.0;
  int frames = 1;
  std::string out_dir = "tof-sim-out";
  bool no_preview = false;
  sim::SceneOptions scene_options;
};

Status RunRender(SensorFlags sensor_flags,
                 const RenderFlags& f,
                 bool rows_given,
                 bool cols_given) {
  if (f.frames < 1) return tof::InvalidArgument("--frames must be >= 1");
  // A transient cube fixes the scene size (one profile per macro-pixel).
  StatusOr<sim::Scene> scene = tof::InvalidArgument("unset");
  if (!f.transient_npy.empty()) {
    std::cerr << "tof-sim: loading transient cube " << f.transient_npy << "\n";
    scene = sim::LoadTransientScene(
        f.transient_npy, f.bin_width_s, f.transient_start_s, f.transient_scale);
    if (!scene.ok()) return scene.status();
    const int rows = scene->rows() * sensor_flags.tile_height;
    const int cols = scene->cols() * sensor_flags.tile_width;
    if ((rows_given && sensor_flags.rows != rows) ||
        (cols_given && sensor_flags.cols != cols)) {
      return tof::InvalidArgument(
          "--rows/--cols " + std::to_string(sensor_flags.rows) + "x" +
          std::to_string(sensor_flags.cols) +
          " contradict the transient cube (" + std::to_string(scene->rows()) +
          "x" + std::to_string(scene->cols()) + " macro-pixels = " +
          std::to_string(rows) + "x" + std::to_string(cols) + " subpixels)");
    }
    sensor_flags.rows = rows;
    sensor_flags.cols = cols;
  }
  StatusOr<sim::SensorModel> sensor = MakeSensor(sensor_flags);
  if (!sensor.ok()) return sensor.status();
  if (f.transient_npy.empty()) {
    sim::SceneOptions options = f.scene_options;
    options.macro_rows = sensor->config().macro_rows();
    options.macro_cols = sensor->config().macro_cols();
    options.base_frequency_hz = sensor->config().base_frequency_hz();
    scene = sim::MakeBuiltinScene(f.scene, options);
    if (!scene.ok()) return scene.status();
  }
  TOF_RETURN_IF_ERROR(MakeOutDir(f.out_dir));
  tof::WorkerPool pool(sensor_flags.threads);
  const auto start = std::chrono::steady_clock::now();
  StatusOr<sim::CleanFrame> clean = sensor->RenderClean(*scene, &pool);
  if (!clean.ok()) return clean.status();
  const sim::SensorConfig& cfg = sensor->config();
  const std::string dir = f.out_dir + "/";
  const std::vector<std::int64_t> frame_shape = {
      f.frames, cfg.rows, cfg.cols, cfg.samples_per_subpixel()};
  // Frames are streamed to disk one by one (a long run need not fit in
  // memory); frame 0 is kept for the preview.
  StatusOr<std::vector<std::byte>> header =
      io::NpyHeader(io::NpyDtype::kFloat32, frame_shape);
  if (!header.ok()) return header.status();
  const std::string frames_path = dir + "frames.npy";
  std::ofstream frames_file(frames_path, std::ios::binary | std::ios::trunc);
  if (!frames_file) {
    return tof::InvalidArgument("cannot create '" + frames_path + "'");
  }
  frames_file.write(reinterpret_cast<const char*>(header->data()),
                    static_cast<std::streamsize>(header->size()));
  std::vector<float> samples, first;
  for (int k = 0; k < f.frames; ++k) {
    TOF_RETURN_IF_ERROR(sensor->Finish(*clean, k, &samples, &pool));
    frames_file.write(
        reinterpret_cast<const char*>(samples.data()),
        static_cast<std::streamsize>(samples.size() * sizeof(float)));
    if (!frames_file) {
      return tof::InvalidArgument("cannot write '" + frames_path + "'");
    }
    if (k == 0) first = samples;
    if (f.frames > 1 &&
        ((k + 1) % std::max(1, f.frames / 10) == 0 || k + 1 == f.frames)) {
      std::cerr << "tof-sim: frame " << (k + 1) << "/" << f.frames << "\n";
    }
  }
  frames_file.close();
  if (!frames_file) {
    return tof::InvalidArgument("cannot write '" + frames_path + "'");
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();

  const sim::GroundTruth truth = scene->MakeGroundTruth();
  const std::int64_t mr = truth.rows, mc = truth.cols;
  const std::size_t plane = truth.plane_size();
  const std::vector<std::int64_t> planes_shape = {truth.max_paths, mr, mc};
  const std::vector<std::int64_t> plane_shape = {mr, mc};
  TOF_RETURN_IF_ERROR(io::WriteNpyFloat32(
      dir + "truth_depth_m.npy", planes_shape, truth.depth_m));
  TOF_RETURN_IF_ERROR(io::WriteNpyFloat32(
      dir + "truth_amplitude.npy", planes_shape, truth.amplitude));
  for (int k = 0; k < truth.max_paths; ++k) {
    const std::span<const float> d(truth.depth_m.data() + k * plane, plane);
    const std::span<const float> a(truth.amplitude.data() + k * plane, plane);
    TOF_RETURN_IF_ERROR(io::WriteNpyFloat32(
        dir + "truth_path" + std::to_string(k) + "_depth_m.npy",
        plane_shape,
        d));
    TOF_RETURN_IF_ERROR(io::WriteNpyFloat32(
        dir + "truth_path" + std::to_string(k) + "_amplitude.npy",
        plane_shape,
        a));
  }
  TOF_RETURN_IF_ERROR(io::WriteNpyUint8(
      dir + "truth_path_count.npy", plane_shape, truth.path_count));
  TOF_RETURN_IF_ERROR(
      io::WriteNpyFloat32(dir + "truth_first_return_depth_m.npy",
                          plane_shape,
                          truth.first_return_depth_m));
  TOF_RETURN_IF_ERROR(io::WriteNpyFloat32(
      dir + "truth_dominant_depth_m.npy", plane_shape, truth.dominant_depth_m));
  if (!f.no_preview) {
    // Truth: nearest path, colour-mapped over the scene's depth range.
    float lo = INFINITY, hi = -INFINITY;
    for (float v : truth.depth_m) {
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    if (!(hi > lo)) {
      lo = 0.0f;
      hi = std::isfinite(hi) ? hi + 1.0f : 1.0f;
    }
    for (int k = 0; k < truth.max_paths; ++k) {
      const std::span<const float> d(truth.depth_m.data() + k * plane, plane);
      TOF_RETURN_IF_ERROR(io::WriteColormappedPng(
          dir + "preview_truth_path" + std::to_string(k) + "_depth.png",
          truth.rows,
          truth.cols,
          d,
          lo,
          hi,
          io::Colormap::kTurbo));
    }
    // All path planes side by side (path 0 left), 2 black columns apart.
    constexpr int kGap = 2;
    const int wide =
        truth.max_paths * truth.cols + (truth.max_paths - 1) * kGap;
    std::vector<float> strip(static_cast<std::size_t>(truth.rows) * wide, NAN);
    for (int k = 0; k < truth.max_paths; ++k) {
      for (int r = 0; r < truth.rows; ++r) {
        for (int c = 0; c < truth.cols; ++c) {
          strip[static_cast<std::size_t>(r) * wide + k * (truth.cols + kGap) +
                c] =
              truth.depth_m[k * plane +
                            static_cast<std::size_t>(r) * truth.cols + c];
        }
      }
    }
    TOF_RETURN_IF_ERROR(io::WriteColormappedPng(dir + "preview_truth.png",
                                                truth.rows,
                                                wide,
                                                strip,
                                                lo,
                                                hi,
                                                io::Colormap::kTurbo));
    // Frame 0: the tap sum (four-tap) or |differential| per subpixel.
    std::vector<float> intensity(static_cast<std::size_t>(cfg.rows) * cfg.cols);
    const int per = cfg.samples_per_subpixel();
    float imax = 0.0f;
    for (std::size_t s = 0; s < intensity.size(); ++s) {
      const float* v = &first[s * per];
      intensity[s] =
          per == 4 ? v[0] + v[1] + v[2] + v[3] : std::hypot(v[0], v[1]);
      imax = std::max(imax, intensity[s]);
    }
    TOF_RETURN_IF_ERROR(io::WriteGreyscalePng(dir + "preview_frame0.png",
                                              cfg.rows,
                                              cfg.cols,
                                              intensity,
                                              0.0,
                                              imax > 0 ? imax : 1.0));
  }
  JsonObject json;
  json.Add("kind", "frames");
  json.Add("scene", scene->name());
  json.Add("frames", f.frames);
  json.Add("max_paths", truth.max_paths);
  json.Add("has_diffuse", truth.has_diffuse ? 1.0 : 0.0);
  json.Add("frames_file", "frames.npy");
  json.Add("frames_shape",
           std::vector<int>(frame_shape.begin(), frame_shape.end()));
  AddSensorMetadata(*sensor, &json);
  TOF_RETURN_IF_ERROR(WriteText(dir + "sim.json", json.str()));
  std::cerr << "tof-sim: wrote " << f.frames << " frame(s) of scene '"
            << scene->name() << "' (" << cfg.rows << "x" << cfg.cols
            << " subpixels, " << sim::LayoutName(cfg.layout) << ") to "
            << f.out_dir << " in " << seconds << " s\n";
  return Status::Ok();
}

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

int main(int argc, char** argv) {
  CLI::App app{
      "tof-sim: simulated single-shot multifrequency iToF sensor. 'render' "
      "makes raw frames (.npy float32 [frames][rows][cols][taps]) with ground "
      "truth per path (.npy), PNG previews and sim.json; 'sweep' makes a "
      "calibration sweep (delays + measured phasors) for self-compensation."};
  app.require_subcommand(1);
  SensorFlags render_sensor, sweep_sensor;
  RenderFlags render;
  SweepFlags sweep;

  CLI::App* render_cmd = app.add_subcommand("render", "Make frames of a scene");
  AddSensorFlags(render_cmd, &render_sensor);
  std::string scene_help = "Built-in scene:";
  for (const auto& name : sim::BuiltinSceneNames()) scene_help += " " + name;
  render_cmd->add_option("--scene", render.scene, scene_help)
      ->capture_default_str();
  render_cmd->add_option(
      "--transient-npy",
      render.transient_npy,
      "Transient cube .npy (rows x cols x bins, float32/64), "
      "one profile per macro-pixel; replaces --scene");
  render_cmd
      ->add_option(
          "--bin-width-s", render.bin_width_s, "Transient bin width, s")
      ->capture_default_str();
  render_cmd
      ->add_option("--transient-start-s",
                   render.transient_start_s,
                   "Delay of the start of bin 0, s")
      ->capture_default_str();
  render_cmd
      ->add_option("--transient-scale",
                   render.transient_scale,
                   "Multiplies every transient bin (photometry)")
      ->capture_default_str();
  render_cmd->add_option("--frames", render.frames, "Frames to make")
      ->capture_default_str();
  render_cmd->add_option("--out-dir", render.out_dir, "Output directory")
      ->capture_default_str();
  render_cmd->add_flag(
      "--no-preview", render.no_preview, "Skip the PNG previews");
  sim::SceneOptions& so = render.scene_options;
  render_cmd->add_option("--plane-depth-m", so.plane_depth_m, "plane: depth, m")
      ->capture_default_str();
  render_cmd
      ->add_option("--background-min-m",
                   so.background_min_m,
                   "two/three-bounce: background depth at the left, m")
      ->capture_default_str();
  render_cmd
      ->add_option("--background-max-m",
                   so.background_max_m,
                   "two/three-bounce: background depth at the right, m")
      ->capture_default_str();
  render_cmd
      ->add_option("--layer-depths-m",
                   so.layer_depths_m,
                   "two/three-bounce: depths of the extra layers, m")
      ->capture_default_str()
      ->expected(1, 2);
  render_cmd
      ->add_option("--amplitude-ratios",
                   so.amplitude_ratios,
                   "two/three-bounce: amplitude of the 2nd and 3rd path "
                   "relative to the nearest")
      ->capture_default_str()
      ->expected(1, 2);
  render_cmd
      ->add_option("--corner-depth-m",
                   so.corner_depth_m,
                   "corner: distance to the corner line, m")
      ->capture_default_str();
  render_cmd
      ->add_option(
          "--corner-albedo", so.corner_albedo, "corner: wall albedo (0..1)")
      ->capture_default_str();
  render_cmd
      ->add_option("--corner-fov-deg",
                   so.corner_fov_deg,
                   "corner: horizontal field of view, degrees")
      ->capture_default_str();

  CLI::App* sweep_cmd = app.add_subcommand("sweep", "Make a calibration sweep");
  AddSensorFlags(sweep_cmd, &sweep_sensor);
  sweep_cmd->add_option("--steps", sweep.options.steps, "Delays in the sweep")
      ->capture_default_str();
  sweep_cmd
      ->add_option("--step-s",
                   sweep.options.step_s,
                   "Delay step, s (0 = one period / steps)")
      ->capture_default_str();
  sweep_cmd
      ->add_option(
          "--start-delay-s", sweep.options.start_delay_s, "First delay, s")
      ->capture_default_str();
  sweep_cmd
      ->add_option("--target-amplitude",
                   sweep.options.target_amplitude,
                   "Target amplitude (1 = reference)")
      ->capture_default_str();
  sweep_cmd
      ->add_option("--frames-per-step",
                   sweep.options.frames_per_step,
                   "Frames averaged per delay")
      ->capture_default_str();
  sweep_cmd
      ->add_option("--roi-rows",
                   sweep.options.roi_macro_rows,
                   "Macro-pixel rows averaged (0 = all)")
      ->capture_default_str();
  sweep_cmd
      ->add_option("--roi-cols",
                   sweep.options.roi_macro_cols,
                   "Macro-pixel columns averaged (0 = all)")
      ->capture_default_str();
  sweep_cmd->add_option("--out-dir", sweep.out_dir, "Output directory")
      ->capture_default_str();

  CLI11_PARSE(app, argc, argv);
  Status status;
  if (render_cmd->parsed()) {
    status = RunRender(render_sensor,
                       render,
                       render_cmd->count("--rows") > 0,
                       render_cmd->count("--cols") > 0);
  } else {
    status = RunSweep(sweep_sensor, sweep);
  }
  if (!status.ok()) {
    std::cerr << "tof-sim: error: " << status.ToString() << "\n";
    return 1;
  }
  return 0;
}
