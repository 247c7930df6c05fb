// tof-client stream: simulate a scene, stream it to a server, save the
// per-path depth maps and print per-path RMSE against the ground truth.
// tof-client record: the same frames into a recording file instead.

#include <cmath>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "sim_flags.h"
#include "stream_session.h"
#include "tof/client/recording.h"
#include "tof/client/simulated_camera.h"
#include "tof/client/stream_options.h"
#include "tof/io/npy.h"

namespace tof::client::cli {
namespace {

// Bound on frames per run, so a typo cannot start an endless stream.
constexpr std::uint64_t kMaxFrames = 1'000'000;

struct StreamFlags {
  SimulationOptions simulation;
  ReconstructionOptions reconstruction;
  OutputFlags output;
  std::uint64_t frames = 10;
  double rate_hz = 10.0;
};

// Validates what CLI11 cannot (ranges that depend on each other).
Status ValidateFrames(std::uint64_t frames, double rate_hz) {
  if (frames < 1 || frames > kMaxFrames) {
    return InvalidArgument("--frames " + std::to_string(frames) +
                           " is not in [1, " + std::to_string(kMaxFrames) +
                           "]");
  }
  if (!(rate_hz >= 0) || !std::isfinite(rate_hz) || rate_hz > 1e5) {
    return InvalidArgument(
        "--rate-hz must be in [0, 100000] (0 = as fast "
        "as the server takes frames)");
  }
  return Status::Ok();
}

// What `stream` and `record` both start from: the simulated camera and the
// stream configuration its frames go with.
struct SimulatedSource {
  SimulatedCamera camera;
  tof::v1::StreamConfig config;
};

// Validates --frames / --rate-hz, builds the camera and the stream config;
// any error is bad input (the message names the flag).
StatusOr<SimulatedSource> MakeSimulatedSource(
    std::uint64_t frames,
    double rate_hz,
    const SimulationOptions& simulation,
    const ReconstructionOptions& reconstruction) {
  TOF_RETURN_IF_ERROR(ValidateFrames(frames, rate_hz));
  StatusOr<SimulatedCamera> camera = SimulatedCamera::Create(simulation);
  if (!camera.ok()) return camera.status();
  StatusOr<tof::v1::StreamConfig> config = MakeStreamConfig(
      reconstruction, camera->sensor().config(), simulation.sensor_id);
  if (!config.ok()) return config.status();
  return SimulatedSource{std::move(*camera), std::move(*config)};
}

}  // namespace

void AddStreamCommand(CLI::App* app,
                      ConnectionFlags* connection,
                      int* exit_code) {
  auto* cmd = app->add_subcommand(
      "stream",
      "Simulate a scene with sensor-sim, stream N frames to the server, save "
      "per-path depth maps (.npy + PNG) and print per-path RMSE against the "
      "ground truth");
  auto flags = std::make_shared<StreamFlags>();
  AddSimulationFlags(cmd, &flags->simulation);
  AddReconstructionFlags(cmd, &flags->reconstruction);
  AddOutputFlags(cmd, &flags->output);
  cmd->add_option("--frames", flags->frames, "Frames to stream")
      ->capture_default_str();
  cmd->add_option("--rate-hz",
                  flags->rate_hz,
                  "Frames per second (0 = as fast as the server takes them)")
      ->capture_default_str();
  cmd->callback([=] {
    StatusOr<SimulatedSource> source =
        MakeSimulatedSource(flags->frames,
                            flags->rate_hz,
                            flags->simulation,
                            flags->reconstruction);
    if (!source.ok()) {
      PrintError(source.status());
      *exit_code = kExitBadInput;
      return;
    }
    auto shared_camera =
        std::make_shared<const SimulatedCamera>(std::move(source->camera));
    SessionSpec spec;
    spec.config = std::move(source->config);
    const std::uint64_t frames = flags->frames;
    const double rate_hz = flags->rate_hz;
    spec.source = [shared_camera, frames, rate_hz](
                      std::uint64_t index,
                      tof::v1::RawFrame* frame) -> StatusOr<bool> {
      if (index >= frames) return false;
      TOF_RETURN_IF_ERROR(shared_camera->RenderFrame(index, rate_hz, frame));
      return true;
    };
    spec.total_frames = frames;
    spec.run.rate_hz = rate_hz;
    spec.run.failover = connection->failover;
    // Default deadline: the schedule plus a generous margin per frame.
    spec.run.deadline_s = EffectiveDeadline(
        *connection,
        60.0 + (rate_hz > 0 ? frames / rate_hz : 0.0) + 2.0 * frames);
    const sim::GroundTruth& truth = shared_camera->truth();
    spec.truth_rows = truth.rows;
    spec.truth_cols = truth.cols;
    spec.truth_paths = truth.max_paths;
    spec.truth_depth_m = truth.depth_m;
    spec.range_m = shared_camera->sensor().config().plan.unambiguous_range_m();
    std::ostringstream header;
    header << "stream target=" << connection->channel.target
           << " scene=" << flags->simulation.scene << " frames=" << frames
           << " rate_hz=" << rate_hz << " rows=" << flags->simulation.rows
           << " cols=" << flags->simulation.cols
           << " correlation=" << flags->simulation.correlation << " noise="
           << (std::isfinite(flags->simulation.snr_db)
                   ? "snr" + std::to_string(flags->simulation.snr_db) + "dB"
                   : flags->simulation.noise)
           << " method=" << flags->reconstruction.method
           << " max_paths=" << flags->reconstruction.max_paths << " refine="
           << (flags->reconstruction.refine.empty()
                   ? "none"
                   : flags->reconstruction.refine);
    spec.header = header.str();
    *exit_code = RunStreamSession(*connection, flags->output, std::move(spec));
  });
}

void AddRecordCommand(CLI::App* app, int* exit_code) {
  auto* cmd = app->add_subcommand(
      "record",
      "Simulate a scene and write its frames to a recording (length-delimited "
      "tof.v1.ReconstructRequest: the StreamConfig, then RawFrames) for "
      "`replay`");
  struct RecordFlags {
    SimulationOptions simulation;
    ReconstructionOptions reconstruction;
    std::string file;
    std::string truth_out;
    std::uint64_t frames = 10;
    double rate_hz = 10.0;
  };
  auto flags = std::make_shared<RecordFlags>();
  cmd->add_option("file", flags->file, "Recording to write")->required();
  AddSimulationFlags(cmd, &flags->simulation);
  AddReconstructionFlags(cmd, &flags->reconstruction);
  cmd->add_option("--frames", flags->frames, "Frames to record")
      ->capture_default_str();
  cmd->add_option(
         "--rate-hz", flags->rate_hz, "Frame rate for the capture timestamps")
      ->capture_default_str();
  cmd->add_option("--truth-out",
                  flags->truth_out,
                  "Also write the scene's ground-truth depth planes "
                  "(float32 [paths][rows][cols] .npy) for `replay --truth`");
  cmd->callback([=] {
    StatusOr<SimulatedSource> source =
        MakeSimulatedSource(flags->frames,
                            flags->rate_hz,
                            flags->simulation,
                            flags->reconstruction);
    if (!source.ok()) {
      PrintError(source.status());
      *exit_code = kExitBadInput;
      return;
    }
    StatusOr<std::unique_ptr<RecordingWriter>> writer =
        RecordingWriter::Create(flags->file, source->config);
    if (!writer.ok()) {
      PrintError(writer.status());
      *exit_code = kExitBadInput;
      return;
    }
    tof::v1::RawFrame frame;
    for (std::uint64_t i = 0; i < flags->frames; ++i) {
      Status s = source->camera.RenderFrame(i, flags->rate_hz, &frame);
      if (s.ok()) s = (*writer)->Append(frame);
      if (!s.ok()) {
        PrintError(s);
        *exit_code = kExitFailure;
        return;
      }
    }
    Status closed = (*writer)->Close();
    if (!closed.ok()) {
      PrintError(closed);
      *exit_code = kExitFailure;
      return;
    }
    std::cout << "recorded file=" << flags->file
              << " frames=" << (*writer)->frames_written()
              << " scene=" << flags->simulation.scene << "\n";
    if (!flags->truth_out.empty()) {
      const sim::GroundTruth& truth = source->camera.truth();
      const std::vector<std::int64_t> shape = {
          truth.max_paths, truth.rows, truth.cols};
      Status s = io::WriteNpyFloat32(flags->truth_out, shape, truth.depth_m);
      if (!s.ok()) {
        PrintError(s);
        *exit_code = kExitFailure;
        return;
      }
      std::cout << "wrote " << flags->truth_out << "\n";
    }
    *exit_code = kExitOk;
  });
}

}  // namespace tof::client::cli
