#include "stream_session.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "tof/client/depth_output.h"
#include "tof/client/latency_stats.h"
#include "tof/wire/depth_result_codec.h"

namespace tof::client::cli {
namespace {

ProgressLine::Mode ParseProgressMode(const std::string& mode) {
  if (mode == "always") return ProgressLine::Mode::kAlways;
  if (mode == "never") return ProgressLine::Mode::kNever;
  return ProgressLine::Mode::kAuto;
}

// "frame_000042_": the file prefix of frame 42 under --save all.
std::string FramePrefix(std::uint64_t index) {
  char buffer[32];
  std::snprintf(buffer,
                sizeof(buffer),
                "frame_%06llu_",
                static_cast<unsigned long long>(index));
  return buffer;
}

}  // namespace

void AddOutputFlags(CLI::App* app, OutputFlags* flags) {
  app->add_option("--out-dir",
                  flags->out_dir,
                  "Directory for depth maps (.npy, colour-mapped .png)")
      ->capture_default_str();
  app->add_option(
         "--save", flags->save, "Which frames to save: last, all, none")
      ->check(CLI::IsMember({"last", "all", "none"}))
      ->capture_default_str();
  app->add_option("--png-scale",
                  flags->png_scale,
                  "Image pixels per macro-pixel side in the PNGs (0 = auto: "
                  "at least 256 pixels wide)")
      ->check(CLI::Range(0, kMaxPngScale))
      ->capture_default_str();
  app->add_option("--progress",
                  flags->progress,
                  "Progress bar on stderr: auto (terminal only), always, "
                  "never")
      ->check(CLI::IsMember({"auto", "always", "never"}))
      ->capture_default_str();
}

int RunStreamSession(const ConnectionFlags& connection,
                     const OutputFlags& output,
                     SessionSpec spec) {
  if (output.save != "none") {
    std::error_code error;
    std::filesystem::create_directories(output.out_dir, error);
    if (error) {
      PrintError("cannot create --out-dir '" + output.out_dir +
                 "': " + error.message());
      return kExitBadInput;
    }
  }
  auto channel = ConnectOrPrint(connection);
  if (!channel) return kExitBadInput;
  auto stub = tof::v1::Reconstruction::NewStub(channel);

  const bool have_truth = !spec.truth_depth_m.empty();
  const DepthPlanesView truth{
      spec.truth_rows, spec.truth_cols, spec.truth_paths, spec.truth_depth_m};
  DepthRange png_range{0.0, 1.0};
  if (have_truth) {
    png_range = AutoDepthRange(std::span<const DepthPlanesView>(&truth, 1));
  }
  bool range_from_first_result = !have_truth;
  auto png_scale = [&](int rows, int cols) {
    return output.png_scale > 0 ? output.png_scale : AutoPngScale(rows, cols);
  };

  std::cout << spec.header << "\n" << std::flush;
  PathRmseAccumulator rmse(spec.range_m);
  std::vector<double> latencies;
  std::vector<std::string> written;
  Status save_status = Status::Ok();
  Status decode_status = Status::Ok();
  std::string calibration;
  std::string method;
  tof::v1::DepthResult last_ok;
  bool have_last = false;
  std::uint64_t received = 0;
  ProgressLine progress(ParseProgressMode(output.progress));
  const auto start = std::chrono::steady_clock::now();

  auto save = [&](const std::string& prefix, const DepthMaps& maps) {
    const DepthPlanesView view{
        maps.rows, maps.cols, maps.max_paths, maps.depth_m};
    if (range_from_first_result) {
      png_range = AutoDepthRange(std::span<const DepthPlanesView>(&view, 1));
      range_from_first_result = false;
    }
    Status s = WriteDepthOutputs(output.out_dir,
                                 prefix,
                                 view,
                                 maps.amplitude,
                                 png_range,
                                 png_scale(maps.rows, maps.cols),
                                 &written);
    if (!s.ok() && save_status.ok()) save_status = s;
  };

  const StreamRunReport report = RunReconstructStream(
      *stub,
      spec.config,
      spec.source,
      [&](std::uint64_t index,
          const tof::v1::DepthResult& result,
          double latency_s) {
        ++received;
        latencies.push_back(latency_s);
        if (calibration.empty() && !result.calibration_id().empty()) {
          calibration = result.calibration_id() + " v" +
                        std::to_string(result.calibration_version());
        }
        if (method.empty()) method = tof::v1::Method_Name(result.method());
        if (result.status_code() == 0) {
          StatusOr<DepthMaps> maps = wire::DepthMapsFromProto(result);
          if (!maps.ok()) {
            if (decode_status.ok()) decode_status = maps.status();
          } else {
            if (have_truth) {
              Status added = rmse.Add(
                  truth,
                  {maps->rows, maps->cols, maps->max_paths, maps->depth_m});
              if (!added.ok() && decode_status.ok()) decode_status = added;
            }
            if (output.save == "all") {
              save(FramePrefix(index), *maps);
            } else if (output.save == "last") {
              last_ok = result;
              have_last = true;
            }
          }
        } else {
          progress.Finish();
          std::cerr << "tof-client: frame " << result.frame_id() << ": "
                    << RpcCodeName(result.status_code()) << ": "
                    << result.error_message() << "\n";
        }
        const double elapsed = std::chrono::duration<double>(
                                   std::chrono::steady_clock::now() - start)
                                   .count();
        char rate[64];
        std::snprintf(rate,
                      sizeof(rate),
                      "  %.1f frames/s",
                      elapsed > 0 ? received / elapsed : 0.0);
        progress.Update((spec.total_frames > 0
                             ? ProgressBar(received, spec.total_frames, 30)
                             : std::to_string(received) + " frames") +
                            rate,
                        received == spec.total_frames);
      },
      spec.run);
  progress.Finish();

  if (have_last) {
    StatusOr<DepthMaps> maps = wire::DepthMapsFromProto(last_ok);
    if (maps.ok()) save("", *maps);
  }
  if (have_truth && output.save != "none" && report.ok > 0) {
    Status s = WriteDepthOutputs(output.out_dir,
                                 "truth_",
                                 truth,
                                 {},
                                 png_range,
                                 png_scale(truth.rows, truth.cols),
                                 &written);
    if (!s.ok() && save_status.ok()) save_status = s;
  }

  // Summary.
  std::string errors;
  for (const auto& [name, count] : report.errors_by_status) {
    errors += " " + name + "=" + std::to_string(count);
  }
  char line[512];
  std::snprintf(line,
                sizeof(line),
                "frames sent=%llu received=%llu ok=%llu errors=%s "
                "elapsed_s=%.3f fps=%.2f\n",
                static_cast<unsigned long long>(report.sent),
                static_cast<unsigned long long>(report.received),
                static_cast<unsigned long long>(report.ok),
                errors.empty() ? "none" : errors.c_str() + 1,
                report.elapsed_s,
                report.elapsed_s > 0 ? report.ok / report.elapsed_s : 0.0);
  std::cout << line;
  std::snprintf(line,
                sizeof(line),
                "failover reconnects=%llu frames_resent=%llu frames_lost=%llu "
                "duplicates_dropped=%llu calibration_mismatches=%llu\n",
                static_cast<unsigned long long>(report.reconnects),
                static_cast<unsigned long long>(report.frames_resent),
                static_cast<unsigned long long>(report.frames_lost),
                static_cast<unsigned long long>(report.duplicates),
                static_cast<unsigned long long>(report.calibration_mismatches));
  std::cout << line;
  if (!method.empty()) {
    std::cout << "result method=" << method
              << " calibration=" << (calibration.empty() ? "none" : calibration)
              << "\n";
  }
  const LatencySummary lat = Summarize(latencies);
  if (lat.count > 0) {
    std::snprintf(line,
                  sizeof(line),
                  "latency_ms p50=%.3f p95=%.3f p99=%.3f max=%.3f\n",
                  1e3 * lat.p50_s,
                  1e3 * lat.p95_s,
                  1e3 * lat.p99_s,
                  1e3 * lat.max_s);
    std::cout << line;
  }
  if (have_truth && report.ok > 0) {
    const RmseReport r = rmse.Report();
    std::cout << FormatRmseLines(r);
    for (const PathRmse& p : r.paths) {
      if (p.pixels == 0) {
        std::snprintf(line,
                      sizeof(line),
                      "  path %d: not recovered (%zu pixel-frames missing)\n",
                      p.path + 1,
                      p.missing);
      } else {
        std::snprintf(line,
                      sizeof(line),
                      "  path %d: RMSE %.2f cm over %zu pixel-frames, worst "
                      "%.2f cm, %zu missing\n",
                      p.path + 1,
                      100 * p.rmse_m,
                      p.pixels,
                      100 * p.max_abs_error_m,
                      p.missing);
      }
      std::cout << line;
    }
    std::cout << "  spurious paths (matched to no true path): " << r.spurious
              << "\n";
  }
  for (const std::string& path : written) std::cout << "wrote " << path << "\n";

  int exit_code = kExitOk;
  if (!report.final_status.ok()) {
    PrintError("stream ended with " + GrpcStatusToString(report.final_status));
    exit_code = kExitFailure;
  }
  if (!report.source_status.ok()) {
    PrintError("frame source: " + report.source_status.ToString());
    exit_code = kExitFailure;
  }
  if (!decode_status.ok()) {
    PrintError("bad result: " + decode_status.ToString());
    exit_code = kExitFailure;
  }
  if (!save_status.ok()) {
    PrintError(save_status);
    exit_code = kExitFailure;
  }
  if (report.ok != report.sent || report.out_of_order > 0 ||
      report.calibration_mismatches > 0) {
    if (exit_code == kExitOk) {
      PrintError(
          std::to_string(report.sent - report.ok) +
          " frame(s) did not come back OK" +
          (report.out_of_order > 0
               ? ", " + std::to_string(report.out_of_order) + " out of order"
               : "") +
          (report.calibration_mismatches > 0
               ? ", " + std::to_string(report.calibration_mismatches) +
                     " with another calibration version"
               : ""));
    }
    exit_code = kExitFailure;
  }
  return exit_code;
}

}  // namespace tof::client::cli
