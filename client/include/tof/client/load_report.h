#pragma once
// The outcome of a tof-loadgen run, aggregated over its streams, as text
// and as JSON.
//
//   throughput   frames_per_s = OK results / wall time, macro_pixels_per_s =
//                frames_per_s * macro-pixels per frame; wall time runs from
//                the first frame sent to the last result received (frame
//                pre-rendering and connection set-up are outside it)
//   latency      per frame, send -> result, nearest-rank percentiles over
//                every frame of every stream (latency_stats.h)
//   errors       per-frame error results by status name, plus failed
//                streams as "stream:<CODE>"
//   frames_lost  frames sent minus results received (any status); a
//                healthy server gives 0, and so does failover when a server
//                goes away (its unanswered frames are re-sent elsewhere)
//   failover     reconnects, frames re-sent, duplicate results dropped,
//                results under another calibration version than the
//                stream's first
//   loadgen CPU  the load generator's own user + system CPU time over the
//                run (all its threads, getrusage), and that per result
//                received: what the measurement takes from the cores it
//                shares with a local server

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tof/client/latency_stats.h"
#include "tof/client/stream_runner.h"

namespace tof::client {

struct LoadRunInfo {
  std::string target;
  int streams = 0;
  double rate_hz = 0;  // per stream, 0 = unthrottled
  std::uint32_t max_in_flight = 0;
  std::uint64_t frames_per_stream = 0;  // 0 = until the duration ends
  double duration_s = 0;                // 0 = until the frames are sent
  std::string scene;
  int rows = 0;  // subpixels
  int cols = 0;
  std::int64_t macro_pixels_per_frame = 0;
  std::string method;
  std::string refine;
};

struct LoadReport {
  LoadRunInfo info;
  double wall_s = 0;
  std::uint64_t sent = 0;
  std::uint64_t received = 0;
  std::uint64_t ok = 0;
  std::uint64_t lost = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t reconnects = 0;  // failover, all streams (stream_runner.h)
  std::uint64_t frames_resent = 0;
  std::uint64_t duplicates = 0;
  std::uint64_t calibration_mismatches = 0;
  int failed_streams = 0;
  std::map<std::string, std::uint64_t> errors_by_status;
  // Calls answered per server (gRPC peer): how the streams spread over the
  // replicas (a stream moved by failover counts once per server).
  std::map<std::string, std::uint64_t> calls_by_server;
  double frames_per_s = 0;
  double macro_pixels_per_s = 0;
  LatencySummary latency;
  std::vector<std::string> stream_errors;  // final statuses that were not OK
  double cpu_s = 0;                        // the load generator's CPU time, s
  double cpu_ms_per_frame = 0;  // cpu_s per result received, ms; 0 if none
};

// `cpu_s`: the load generator's user + system CPU time over the run, s.
LoadReport AggregateLoad(const LoadRunInfo& info,
                         const std::vector<StreamRunReport>& streams,
                         std::vector<double> latencies_s,
                         double wall_s,
                         double cpu_s);

// One JSON object (indented), keys as in LoadReport; latencies in seconds.
std::string LoadReportToJson(const LoadReport& report);
// Human-readable summary of key=value fields; the last line is
// "loadgen frames_lost=<n>", the one before it "loadgen cpu_s=<s>
// cpu_ms_per_frame=<ms>".
std::string LoadReportToText(const LoadReport& report);

}  // namespace tof::client
