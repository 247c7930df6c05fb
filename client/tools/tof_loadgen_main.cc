// tof-loadgen: N concurrent Reconstruct streams against one server, bounded
// in time and frame count, loopback (or an opted-in private/test host) only.
// Frames are rendered before the clock starts, so the simulator does not
// bound the measured throughput; one thread drives every stream through one
// completion queue (async_stream_runner.h), so the load generator takes
// little of the CPU it shares with the server.

#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <thread>
#include <vector>

#include "cli_common.h"
#include "sim_flags.h"
#include "tof/client/async_stream_runner.h"
#include "tof/client/health.h"
#include "tof/client/load_options.h"
#include "tof/client/load_report.h"
#include "tof/client/progress.h"
#include "tof/client/simulated_camera.h"
#include "tof/client/stream_options.h"
#include "tof/client/target_policy.h"
#include "tof/wire/resident_message_buffers.h"

namespace tof::client::cli {
namespace {

using Clock = std::chrono::steady_clock;

// How long the servers of a round-robin target have to answer before the
// streams start anyway, s.
constexpr double kServerWaitS = 5.0;

// User + system CPU time of this process (every thread) so far, s.
double ProcessCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto seconds = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) +
           1e-6 * static_cast<double>(t.tv_usec);
  };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

struct LoadgenFlags {
  ConnectionFlags connection;
  LoadOptions load;
  SimulationOptions simulation;
  ReconstructionOptions reconstruction;
  std::string json;               // "" = none, "-" = stdout
  std::string frame_log;          // "" = none
  std::string progress = "auto";  // auto | always | never
};

int Run(LoadgenFlags& f) {
  f.load.target = f.connection.channel.target;
  Status valid = ValidateLoadOptions(f.load);
  if (!valid.ok()) {
    PrintError(valid);
    return kExitBadInput;
  }
  StatusOr<SimulatedCamera> camera = SimulatedCamera::Create(f.simulation);
  if (!camera.ok()) {
    PrintError(camera.status());
    return kExitBadInput;
  }
  StatusOr<tof::v1::StreamConfig> config = MakeStreamConfig(
      f.reconstruction, camera->sensor().config(), f.simulation.sensor_id);
  if (!config.ok()) {
    PrintError(config.status());
    return kExitBadInput;
  }
  auto channel = ConnectOrPrint(f.connection);
  if (!channel) return kExitBadInput;
  // Connect while the frames render: round robin spreads streams only over
  // the servers whose connections are up when each stream starts.
  channel->GetState(/*try_to_connect=*/true);
  std::ofstream frame_log;
  if (!f.frame_log.empty()) {
    frame_log.open(f.frame_log, std::ios::trunc);
    if (!frame_log) {
      PrintError("cannot write --frame-log '" + f.frame_log + "'");
      return kExitBadInput;
    }
  }

  // Pre-render: `prerender` distinct noise realisations per stream, as whole
  // requests that are sent in place (only frame_id and capture_time_ns
  // change; the runner lets a stream's request alone until its write is
  // done).
  const int streams = f.load.streams;
  std::vector<std::vector<tof::v1::ReconstructRequest>> requests(streams);
  for (int s = 0; s < streams; ++s) {
    requests[s].resize(f.load.prerender);
    for (int k = 0; k < f.load.prerender; ++k) {
      Status rendered = camera->RenderFrame(
          static_cast<std::uint64_t>(s) * f.load.prerender + k,
          0.0,
          requests[s][k].mutable_frame());
      if (!rendered.ok()) {
        PrintError(rendered);
        return kExitFailure;
      }
    }
  }
  // Round robin over several servers: each of them answers before the
  // clock starts (WaitForServers says why), so the streams spread over all.
  if (EffectiveLbPolicy(f.connection.channel) == "round_robin") {
    StatusOr<std::size_t> expected =
        CountServerAddresses(f.connection.channel.target);
    if (expected.ok() && *expected > 1) {
      const std::vector<std::string> up =
          WaitForServers(channel, *expected, kServerWaitS);
      if (up.size() < *expected) {
        PrintError("warning: " + std::to_string(up.size()) + " of " +
                   std::to_string(*expected) + " servers of " +
                   f.connection.channel.target + " answered within " +
                   std::to_string(static_cast<int>(kServerWaitS)) +
                   " s; streams go to those that are up");
      }
    }
  }
  const auto& sensor = camera->sensor().config();
  LoadRunInfo info;
  info.target = f.load.target;
  info.streams = streams;
  info.rate_hz = f.load.rate_hz;
  info.max_in_flight = f.load.max_in_flight;
  info.frames_per_stream = f.load.frames_per_stream;
  info.duration_s = f.load.duration_s;
  info.scene = f.simulation.scene;
  info.rows = sensor.rows;
  info.cols = sensor.cols;
  info.macro_pixels_per_frame =
      static_cast<std::int64_t>(sensor.macro_rows()) * sensor.macro_cols();
  info.method = f.reconstruction.method;
  info.refine = f.reconstruction.refine;

  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> total_sent{0};
  std::atomic<std::uint64_t> total_received{0};
  std::atomic<std::uint64_t> total_errors{0};
  std::vector<std::vector<double>> latencies(streams);
  StreamRunOptions run;
  run.rate_hz = f.load.rate_hz;
  run.max_in_flight = f.load.max_in_flight;
  run.stop = &stop;
  run.failover = f.connection.failover;
  // Hard bound: sending stops at duration_s; results get a grace period.
  run.deadline_s = f.load.duration_s + 60.0;

  const Clock::time_point start = Clock::now();
  if (frame_log.is_open()) {
    // received_s counts from start_unix_s, so other tools can place their
    // own events on the same time line.
    char header[96];
    std::snprintf(header,
                  sizeof(header),
                  "# start_unix_s=%.6f\n",
                  std::chrono::duration<double>(
                      std::chrono::system_clock::now().time_since_epoch())
                      .count());
    frame_log << header
              << "stream,frame_id,received_s,latency_s,status_code,"
                 "calibration_version\n";
  }
  std::vector<RequestSource> sources;
  std::vector<ResultSink> sinks;
  for (int s = 0; s < streams; ++s) {
    const std::uint64_t limit = f.load.frames_per_stream;
    sources.push_back([&, s, limit](std::uint64_t index)
                          -> StatusOr<const tof::v1::ReconstructRequest*> {
      if (limit > 0 && index >= limit) return nullptr;
      if (total_sent.fetch_add(1) >= kMaxLoadFrames) return nullptr;
      tof::v1::ReconstructRequest& request =
          requests[s][index % requests[s].size()];
      tof::v1::RawFrame* frame = request.mutable_frame();
      frame->set_frame_id(index);
      frame->set_capture_time_ns(
          std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() -
                                                               start)
              .count());
      return &request;
    });
    sinks.push_back(
        [&, s](std::uint64_t, const tof::v1::DepthResult& r, double latency_s) {
          latencies[s].push_back(latency_s);
          if (frame_log.is_open()) {
            char row[160];
            std::snprintf(
                row,
                sizeof(row),
                "%d,%llu,%.6f,%.6f,%u,%u\n",
                s,
                static_cast<unsigned long long>(r.frame_id()),
                std::chrono::duration<double>(Clock::now() - start).count(),
                latency_s,
                r.status_code(),
                r.calibration_version());
            frame_log << row;
          }
          total_received.fetch_add(1);
          if (r.status_code() != 0) total_errors.fetch_add(1);
        });
  }

  // Progress and the duration bound, beside the thread that drives the
  // streams.
  ProgressLine::Mode mode = f.progress == "always" ? ProgressLine::Mode::kAlways
                            : f.progress == "never" ? ProgressLine::Mode::kNever
                                                    : ProgressLine::Mode::kAuto;
  ProgressLine progress(mode, stderr, 2.0);
  std::atomic<bool> finished{false};
  std::thread watcher([&] {
    std::uint64_t last_received = 0;
    Clock::time_point last = start;
    while (!finished.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      const Clock::time_point now = Clock::now();
      const double elapsed = std::chrono::duration<double>(now - start).count();
      if (elapsed >= f.load.duration_s) stop.store(true);
      const double window = std::chrono::duration<double>(now - last).count();
      if (window >= 1.0) {
        const std::uint64_t received = total_received.load();
        char line[256];
        std::snprintf(line,
                      sizeof(line),
                      "loadgen %.0f/%.0f s  sent=%llu received=%llu  "
                      "%.1f frames/s  errors=%llu",
                      elapsed,
                      f.load.duration_s,
                      static_cast<unsigned long long>(std::min<std::uint64_t>(
                          total_sent.load(), kMaxLoadFrames)),
                      static_cast<unsigned long long>(received),
                      (received - last_received) / window,
                      static_cast<unsigned long long>(total_errors.load()));
        progress.Update(line, true);
        last_received = received;
        last = now;
      }
    }
  });
  auto stub = tof::v1::Reconstruction::NewStub(channel);
  const double cpu_before_s = ProcessCpuSeconds();
  const std::vector<StreamRunReport> reports =
      RunReconstructStreamsAsync(*stub, *config, sources, sinks, run);
  const double cpu_s = ProcessCpuSeconds() - cpu_before_s;
  frame_log.close();
  finished.store(true);
  watcher.join();
  progress.Finish();

  // Wall time: first send to last result over all streams.
  double wall_s = 0;
  for (const StreamRunReport& r : reports)
    wall_s = std::max(wall_s, r.elapsed_s);
  std::vector<double> all;
  for (auto& l : latencies) all.insert(all.end(), l.begin(), l.end());
  const LoadReport report =
      AggregateLoad(info, reports, std::move(all), wall_s, cpu_s);

  if (f.json != "-") std::cout << LoadReportToText(report);
  if (!f.json.empty()) {
    const std::string json = LoadReportToJson(report);
    if (f.json == "-") {
      std::cout << json;
    } else {
      std::ofstream out(f.json, std::ios::trunc);
      out << json;
      if (!out) {
        PrintError("cannot write --json '" + f.json + "'");
        return kExitFailure;
      }
    }
  }
  const bool clean = report.lost == 0 && report.errors_by_status.empty() &&
                     report.out_of_order == 0 &&
                     report.calibration_mismatches == 0 && report.sent > 0;
  return clean ? kExitOk : kExitFailure;
}

}  // namespace
}  // namespace tof::client::cli

int main(int argc, char** argv) {
  // Freed request buffers stay resident, as in tof-server: otherwise each
  // frame's buffer goes back to the kernel and is faulted in again for the
  // next one, CPU the load generator takes from the server it shares the
  // cores with (docs/performance-log.md).
  tof::wire::KeepMessageBuffersResident();
  using namespace tof::client;
  using namespace tof::client::cli;
  SetProgramName("tof-loadgen");
  CLI::App app{
      "tof-loadgen: concurrent Reconstruct streams against a tof-server; "
      "reports throughput, latency percentiles, errors by status and frames "
      "lost. Bounded to <= 600 s and 1e6 frames; loopback targets only unless "
      "--allow-remote-test-host (private/test address ranges only)"};
  LoadgenFlags f;
  f.reconstruction.max_paths = 2;
  AddConnectionFlags(&app, &f.connection);
  app.add_option("--streams", f.load.streams, "Concurrent streams")
      ->capture_default_str();
  app.add_option("--rate-hz",
                 f.load.rate_hz,
                 "Target frames/s per stream on a fixed schedule (0 = "
                 "unthrottled: as fast as each stream accepts)")
      ->capture_default_str();
  app.add_option("--window",
                 f.load.max_in_flight,
                 "At most this many unanswered frames per stream (0 = no "
                 "client limit; gRPC flow control still applies)")
      ->capture_default_str();
  app.add_option("--frames",
                 f.load.frames_per_stream,
                 "Frames per stream (0 = until --duration-s)")
      ->capture_default_str();
  app.add_option("--duration-s",
                 f.load.duration_s,
                 "Stop sending after this many seconds (<= 600)")
      ->capture_default_str();
  app.add_option("--prerender",
                 f.load.prerender,
                 "Distinct frames rendered per stream before the clock "
                 "starts (cycled)")
      ->capture_default_str();
  app.add_flag("--allow-remote-test-host",
               f.load.allow_remote_test_host,
               "Allow a non-loopback target if it resolves only to private "
               "or test ranges (10/8, 172.16/12, 192.168/16, 100.64/10, "
               "198.18/15, TEST-NETs, fc00::/7, 2001:db8::/32)");
  app.add_option("--json",
                 f.json,
                 "Write the report as JSON to this file ('-' = stdout "
                 "instead of text)");
  app.add_option("--frame-log",
                 f.frame_log,
                 "Write one CSV line per result (stream, frame_id, received_s "
                 "since the start, latency_s, status_code, "
                 "calibration_version), in the order each stream delivered "
                 "them");
  app.add_option("--progress",
                 f.progress,
                 "Progress line on stderr: auto, always, never")
      ->check(CLI::IsMember({"auto", "always", "never"}))
      ->capture_default_str();
  AddSimulationFlags(&app, &f.simulation);
  AddReconstructionFlags(&app, &f.reconstruction);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  return Run(f);
}
