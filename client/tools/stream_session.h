#pragma once
// What `stream` and `replay` share: run one Reconstruct stream, show
// progress, save depth maps, and print the summary (and per-path RMSE when
// a ground truth is known).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cli_common.h"
#include "tof/client/path_rmse.h"
#include "tof/client/progress.h"
#include "tof/client/stream_runner.h"
#include "tof/v1/reconstruction.pb.h"

namespace tof::client::cli {

struct OutputFlags {
  std::string out_dir = "out";
  std::string save = "last";      // last | all | none
  std::string progress = "auto";  // auto | always | never
  int png_scale = 0;              // 0 = AutoPngScale
};

// --out-dir --save --progress --png-scale
void AddOutputFlags(CLI::App* app, OutputFlags* flags);

struct SessionSpec {
  tof::v1::StreamConfig config;
  FrameSource source;
  std::uint64_t total_frames = 0;  // for the progress bar; 0 = unknown
  StreamRunOptions run;
  // Ground-truth depth planes (macro-pixels) for RMSE; empty = none.
  int truth_rows = 0;
  int truth_cols = 0;
  int truth_paths = 0;
  std::vector<float> truth_depth_m;
  double range_m = 0;  // unambiguous range for the RMSE wrap
  std::string header;  // first line printed
};

// Runs the session and prints everything; returns the exit code (0 when
// every frame came back OK and the stream ended OK).
int RunStreamSession(const ConnectionFlags& connection,
                     const OutputFlags& output,
                     SessionSpec spec);

}  // namespace tof::client::cli
