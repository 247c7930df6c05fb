// tof-sim render: frames of a built-in scene or of a transient cube
// (frames.npy, float32 [frames][rows][cols][samples per subpixel]) with the
// ground truth per path (.npy), PNG previews and sim.json.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "tof/io/npy.h"
#include "tof/io/png.h"
#include "tof/sim/builtin_scenes.h"
#include "tof/sim/sensor_model.h"
#include "tof/worker_pool.h"

namespace tof::sim::cli {
namespace {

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

}  // namespace

void AddRenderCommand(CLI::App* app, int* exit_code) {
  auto sensor = std::make_shared<SensorFlags>();
  auto render = std::make_shared<RenderFlags>();
  CLI::App* cmd = app->add_subcommand("render", "Make frames of a scene");
  AddSensorFlags(cmd, sensor.get());
  std::string scene_help = "Built-in scene:";
  for (const auto& name : sim::BuiltinSceneNames()) scene_help += " " + name;
  cmd->add_option("--scene", render->scene, scene_help)->capture_default_str();
  cmd->add_option("--transient-npy",
                  render->transient_npy,
                  "Transient cube .npy (rows x cols x bins, float32/64), "
                  "one profile per macro-pixel; replaces --scene");
  cmd->add_option(
         "--bin-width-s", render->bin_width_s, "Transient bin width, s")
      ->capture_default_str();
  cmd->add_option("--transient-start-s",
                  render->transient_start_s,
                  "Delay of the start of bin 0, s")
      ->capture_default_str();
  cmd->add_option("--transient-scale",
                  render->transient_scale,
                  "Multiplies every transient bin (photometry)")
      ->capture_default_str();
  cmd->add_option("--frames", render->frames, "Frames to make")
      ->capture_default_str();
  cmd->add_option("--out-dir", render->out_dir, "Output directory")
      ->capture_default_str();
  cmd->add_flag("--no-preview", render->no_preview, "Skip the PNG previews");
  sim::SceneOptions& so = render->scene_options;
  cmd->add_option("--plane-depth-m", so.plane_depth_m, "plane: depth, m")
      ->capture_default_str();
  cmd->add_option("--background-min-m",
                  so.background_min_m,
                  "two/three-bounce: background depth at the left, m")
      ->capture_default_str();
  cmd->add_option("--background-max-m",
                  so.background_max_m,
                  "two/three-bounce: background depth at the right, m")
      ->capture_default_str();
  cmd->add_option("--layer-depths-m",
                  so.layer_depths_m,
                  "two/three-bounce: depths of the extra layers, m")
      ->capture_default_str()
      ->expected(1, 2);
  cmd->add_option("--amplitude-ratios",
                  so.amplitude_ratios,
                  "two/three-bounce: amplitude of the 2nd and 3rd path "
                  "relative to the nearest")
      ->capture_default_str()
      ->expected(1, 2);
  cmd->add_option("--corner-depth-m",
                  so.corner_depth_m,
                  "corner: distance to the corner line, m")
      ->capture_default_str();
  cmd->add_option(
         "--corner-albedo", so.corner_albedo, "corner: wall albedo (0..1)")
      ->capture_default_str();
  cmd->add_option("--corner-fov-deg",
                  so.corner_fov_deg,
                  "corner: horizontal field of view, degrees")
      ->capture_default_str();
  cmd->callback([=] {
    *exit_code = ExitCodeOrPrint(RunRender(
        *sensor, *render, cmd->count("--rows") > 0, cmd->count("--cols") > 0));
  });
}

}  // namespace tof::sim::cli
