// tof-client replay: stream a recording (the capture-gateway role).

#include <cmath>
#include <iostream>
#include <mutex>
#include <sstream>

#include "commands.h"
#include "stream_session.h"
#include "tof/client/recording.h"
#include "tof/io/npy.h"
#include "tof/wire/stream_config.h"

namespace tof::client::cli {

void AddReplayCommand(CLI::App* app,
                      ConnectionFlags* connection,
                      int* exit_code) {
  auto* cmd = app->add_subcommand(
      "replay",
      "Stream recorded raw frames (length-delimited ReconstructRequest file "
      "from `tof-client record`) to the server");
  struct ReplayFlags {
    std::string file;
    OutputFlags output;
    double rate_hz = 0;
    std::string calibration_id;
    std::string truth;
    std::uint64_t max_frames = 0;
  };
  auto flags = std::make_shared<ReplayFlags>();
  cmd->add_option("file", flags->file, "Recording")
      ->required()
      ->check(CLI::ExistingFile);
  AddOutputFlags(cmd, &flags->output);
  cmd->add_option("--rate-hz",
                  flags->rate_hz,
                  "Frames per second (0 = as fast as the server takes them)")
      ->check(CLI::Range(0.0, 1e5))
      ->capture_default_str();
  cmd->add_option("--calibration-id",
                  flags->calibration_id,
                  "Override the recorded config's calibration id");
  cmd->add_option("--truth",
                  flags->truth,
                  "Ground-truth depth planes (.npy float32 [paths][rows][cols]"
                  ", e.g. from `record --truth-out`): print per-path RMSE")
      ->check(CLI::ExistingFile);
  cmd->add_option("--max-frames",
                  flags->max_frames,
                  "Stop after this many frames (0 = the whole file)");
  cmd->callback([=] {
    StatusOr<std::unique_ptr<RecordingReader>> opened =
        RecordingReader::Open(flags->file);
    if (!opened.ok()) {
      PrintError(opened.status());
      *exit_code = kExitBadInput;
      return;
    }
    std::shared_ptr<RecordingReader> reader = std::move(*opened);
    SessionSpec spec;
    spec.config = reader->config();
    if (!flags->calibration_id.empty()) {
      spec.config.set_calibration_id(flags->calibration_id);
    }
    StatusOr<wire::StreamSettings> settings =
        wire::StreamSettingsFromProto(spec.config);
    if (!settings.ok()) {
      PrintError(flags->file + ": recorded stream configuration: " +
                 settings.status().message());
      *exit_code = kExitBadInput;
      return;
    }
    if (!flags->truth.empty()) {
      StatusOr<io::NpyArray> truth = io::ReadNpy(flags->truth);
      if (!truth.ok()) {
        PrintError(truth.status());
        *exit_code = kExitBadInput;
        return;
      }
      if (truth->dtype != io::NpyDtype::kFloat32 || truth->shape.size() != 3 ||
          truth->shape[1] != settings->macro_rows() ||
          truth->shape[2] != settings->macro_cols()) {
        PrintError(flags->truth + ": expected float32 (paths, " +
                   std::to_string(settings->macro_rows()) + ", " +
                   std::to_string(settings->macro_cols()) + "), got " +
                   io::NpyDtypeName(truth->dtype) + " " +
                   io::ShapeToString(truth->shape));
        *exit_code = kExitBadInput;
        return;
      }
      spec.truth_paths = static_cast<int>(truth->shape[0]);
      spec.truth_rows = static_cast<int>(truth->shape[1]);
      spec.truth_cols = static_cast<int>(truth->shape[2]);
      const auto values = truth->view<float>();
      spec.truth_depth_m.assign(values.begin(), values.end());
      spec.range_m = settings->pipeline.plan.unambiguous_range_m();
    }
    const std::uint64_t max_frames = flags->max_frames;
    spec.source = [reader, max_frames](
                      std::uint64_t index,
                      tof::v1::RawFrame* frame) -> StatusOr<bool> {
      if (max_frames > 0 && index >= max_frames) return false;
      return reader->Next(frame);
    };
    spec.run.rate_hz = flags->rate_hz;
    spec.run.failover = connection->failover;
    spec.run.deadline_s = EffectiveDeadline(*connection, 0.0);
    std::ostringstream header;
    header << "replay target=" << connection->channel.target
           << " file=" << flags->file << " rows=" << spec.config.sensor().rows()
           << " cols=" << spec.config.sensor().cols()
           << " method=" << tof::v1::Method_Name(spec.config.method())
           << " calibration_id="
           << (spec.config.calibration_id().empty()
                   ? "none"
                   : spec.config.calibration_id());
    spec.header = header.str();
    *exit_code = RunStreamSession(*connection, flags->output, std::move(spec));
  });
}

}  // namespace tof::client::cli
