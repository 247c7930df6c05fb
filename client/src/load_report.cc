#include "tof/client/load_report.h"

#include <cstdio>
#include <nlohmann/json.hpp>

#include "tof/client/channel.h"

namespace tof::client {

LoadReport AggregateLoad(const LoadRunInfo& info,
                         const std::vector<StreamRunReport>& streams,
                         std::vector<double> latencies_s,
                         double wall_s,
                         double cpu_s) {
  LoadReport out;
  out.info = info;
  out.wall_s = wall_s;
  out.cpu_s = cpu_s;
  for (const StreamRunReport& s : streams) {
    out.sent += s.sent;
    out.received += s.received;
    out.ok += s.ok;
    out.out_of_order += s.out_of_order;
    out.reconnects += s.reconnects;
    out.frames_resent += s.frames_resent;
    out.duplicates += s.duplicates;
    out.calibration_mismatches += s.calibration_mismatches;
    for (const auto& [name, count] : s.errors_by_status) {
      out.errors_by_status[name] += count;
    }
    for (const std::string& server : s.servers) ++out.calls_by_server[server];
    if (!s.final_status.ok()) {
      ++out.failed_streams;
      out.stream_errors.push_back(GrpcStatusToString(s.final_status));
    }
    if (!s.source_status.ok()) {
      out.stream_errors.push_back("frame source: " +
                                  s.source_status.ToString());
    }
  }
  out.lost = out.sent >= out.received ? out.sent - out.received : 0;
  if (wall_s > 0) {
    out.frames_per_s = static_cast<double>(out.ok) / wall_s;
    out.macro_pixels_per_s =
        out.frames_per_s * static_cast<double>(info.macro_pixels_per_frame);
  }
  if (out.received > 0) {
    out.cpu_ms_per_frame = 1e3 * cpu_s / static_cast<double>(out.received);
  }
  out.latency = Summarize(std::move(latencies_s));
  return out;
}

std::string LoadReportToJson(const LoadReport& r) {
  nlohmann::ordered_json j;
  j["target"] = r.info.target;
  j["streams"] = r.info.streams;
  j["rate_hz_per_stream"] = r.info.rate_hz;
  j["max_in_flight"] = r.info.max_in_flight;
  j["frames_per_stream"] = r.info.frames_per_stream;
  j["duration_limit_s"] = r.info.duration_s;
  j["scene"] = r.info.scene;
  j["rows"] = r.info.rows;
  j["cols"] = r.info.cols;
  j["macro_pixels_per_frame"] = r.info.macro_pixels_per_frame;
  j["method"] = r.info.method;
  j["refine"] = r.info.refine;
  j["wall_s"] = r.wall_s;
  j["frames_sent"] = r.sent;
  j["frames_received"] = r.received;
  j["frames_ok"] = r.ok;
  j["frames_lost"] = r.lost;
  j["out_of_order"] = r.out_of_order;
  j["failover"] = {{"reconnects", r.reconnects},
                   {"frames_resent", r.frames_resent},
                   {"duplicates_dropped", r.duplicates},
                   {"calibration_mismatches", r.calibration_mismatches}};
  j["failed_streams"] = r.failed_streams;
  j["throughput"] = {{"frames_per_s", r.frames_per_s},
                     {"macro_pixels_per_s", r.macro_pixels_per_s}};
  j["latency_s"] = {{"count", r.latency.count},
                    {"mean", r.latency.mean_s},
                    {"p50", r.latency.p50_s},
                    {"p95", r.latency.p95_s},
                    {"p99", r.latency.p99_s},
                    {"max", r.latency.max_s}};
  nlohmann::ordered_json errors = nlohmann::ordered_json::object();
  for (const auto& [name, count] : r.errors_by_status) errors[name] = count;
  j["errors_by_status"] = errors;
  nlohmann::ordered_json servers = nlohmann::ordered_json::object();
  for (const auto& [peer, calls] : r.calls_by_server) servers[peer] = calls;
  j["calls_by_server"] = servers;
  j["stream_errors"] = r.stream_errors;
  j["loadgen_cpu"] = {{"cpu_s", r.cpu_s}, {"ms_per_frame", r.cpu_ms_per_frame}};
  return j.dump(2) + "\n";
}

std::string LoadReportToText(const LoadReport& r) {
  std::string out;
  char line[512];
  std::snprintf(line,
                sizeof(line),
                "loadgen target=%s streams=%d rate_hz=%g frame=%dx%d "
                "(%lld macro-pixels) scene=%s method=%s refine=%s\n",
                r.info.target.c_str(),
                r.info.streams,
                r.info.rate_hz,
                r.info.rows,
                r.info.cols,
                static_cast<long long>(r.info.macro_pixels_per_frame),
                r.info.scene.c_str(),
                r.info.method.c_str(),
                r.info.refine.empty() ? "none" : r.info.refine.c_str());
  out += line;
  std::snprintf(line,
                sizeof(line),
                "frames sent=%llu received=%llu ok=%llu in %.3f s\n",
                static_cast<unsigned long long>(r.sent),
                static_cast<unsigned long long>(r.received),
                static_cast<unsigned long long>(r.ok),
                r.wall_s);
  out += line;
  std::snprintf(line,
                sizeof(line),
                "throughput frames_per_s=%.2f macro_pixels_per_s=%.4g\n",
                r.frames_per_s,
                r.macro_pixels_per_s);
  out += line;
  std::snprintf(line,
                sizeof(line),
                "latency_ms p50=%.3f p95=%.3f p99=%.3f max=%.3f mean=%.3f "
                "(n=%zu)\n",
                1e3 * r.latency.p50_s,
                1e3 * r.latency.p95_s,
                1e3 * r.latency.p99_s,
                1e3 * r.latency.max_s,
                1e3 * r.latency.mean_s,
                r.latency.count);
  out += line;
  if (r.errors_by_status.empty()) {
    out += "errors none\n";
  } else {
    out += "errors";
    for (const auto& [name, count] : r.errors_by_status) {
      out += " " + name + "=" + std::to_string(count);
    }
    out += "\n";
  }
  for (const std::string& e : r.stream_errors)
    out += "stream error: " + e + "\n";
  if (!r.calls_by_server.empty()) {
    out += "servers";
    for (const auto& [peer, calls] : r.calls_by_server) {
      out += " " + peer + "=" + std::to_string(calls);
    }
    out += "\n";
  }
  if (r.out_of_order > 0) {
    out += "out_of_order=" + std::to_string(r.out_of_order) + "\n";
  }
  std::snprintf(
      line,
      sizeof(line),
      "failover reconnects=%llu frames_resent=%llu duplicates_dropped=%llu "
      "calibration_mismatches=%llu\n",
      static_cast<unsigned long long>(r.reconnects),
      static_cast<unsigned long long>(r.frames_resent),
      static_cast<unsigned long long>(r.duplicates),
      static_cast<unsigned long long>(r.calibration_mismatches));
  out += line;
  std::snprintf(line,
                sizeof(line),
                "loadgen cpu_s=%.3f cpu_ms_per_frame=%.3f\n",
                r.cpu_s,
                r.cpu_ms_per_frame);
  out += line;
  out += "loadgen frames_lost=" + std::to_string(r.lost) + "\n";
  return out;
}

}  // namespace tof::client
