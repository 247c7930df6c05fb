#pragma once
// One Reconstruct stream driven from the client side: the StreamConfig,
// then frames paced at a target rate on a writer thread, while the calling
// thread reads the results (one per frame, in frame order) and times each
// one from the moment its frame was handed to gRPC to the arrival of its
// result.

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "tof/status.h"
#include "tof/v1/reconstruction.grpc.pb.h"

namespace tof::client {

// Produces frame `index` (0-based) of the stream into `frame`, with its
// frame_id set. Returns false when there are no more frames; an error stops
// the stream (the results of frames already sent are still read).
using FrameSource = std::function<StatusOr<bool>(std::uint64_t index,
                                                 tof::v1::RawFrame* frame)>;

// Receives each result in order on the reading thread; `latency_s` is the
// time from sending its frame to receiving the result.
using ResultSink = std::function<void(
    std::uint64_t index, const tof::v1::DepthResult& result, double latency_s)>;

// Failover, the capture gateway's promise: when a stream ends with a status
// that means "this server cannot go on, another may" (IsFailoverStatus), the
// runner opens a new stream with the same config, its calibration_version
// pinned to the one the first result named, re-sends every frame that was
// sent but not answered, in order, and goes on. Each frame's result reaches
// the sink exactly once and in order (a result for a frame already answered
// is dropped and counted). A frame is lost only when the reconnects are spent
// (or the stream ends otherwise), and it is counted, never dropped silently.
struct FailoverOptions {
  // Reconnects per stream; 0 = no failover (frames are not retained).
  std::uint32_t max_reconnects = 0;
  // Backoff before reconnect k (k = 1, 2, ... since the last result):
  // initial * 2^(k-1), at most max, times a uniform jitter in [0.5, 1].
  double initial_backoff_s = 0.05;
  double max_backoff_s = 2.0;
};

// UNAVAILABLE (a server gone, draining, or not reachable), CANCELLED by the
// server, RESOURCE_EXHAUSTED (a server at its stream limit), ABORTED.
bool IsFailoverStatus(const grpc::Status& status);

// The delay before reconnect `attempt` (1-based, counted since the last
// result), `unit_jitter` in [0, 1).
double FailoverBackoffSeconds(const FailoverOptions& options,
                              std::uint32_t attempt,
                              double unit_jitter);

struct StreamRunOptions {
  // Frames per second on a fixed schedule t_i = t_0 + i / rate_hz
  // independent of results (open-loop arrivals; a frame the stream could not
  // take in time goes out as soon as it can). 0 = as fast as gRPC flow
  // control accepts.
  double rate_hz = 0;
  // Frames sent but not yet answered, at most (closed-loop window);
  // 0 = no client-side limit.
  std::uint32_t max_in_flight = 0;
  // Deadline of the whole stream, seconds; 0 = none.
  double deadline_s = 0;
  // When set and true, no further frames are sent; results of frames
  // already sent are still awaited.
  const std::atomic<bool>* stop = nullptr;
  FailoverOptions failover;
};

struct StreamRunReport {
  std::uint64_t sent = 0;      // frames written to the stream
  std::uint64_t received = 0;  // results read, any status
  std::uint64_t ok = 0;        // results with status_code 0
  // Per-frame error results by google.rpc code name, and the stream's own
  // final status when it is not OK (key "stream:<CODE>").
  std::map<std::string, std::uint64_t> errors_by_status;
  std::uint64_t out_of_order = 0;  // results whose frame_id was unexpected
  std::uint64_t reconnects = 0;    // new streams opened after a failover status
  std::uint64_t frames_resent = 0;  // frames sent again on a new stream
  // Frames sent and never answered when the stream finally ended.
  std::uint64_t frames_lost = 0;
  std::uint64_t duplicates =
      0;  // results for frames already answered (dropped)
  // Results naming another calibration version than the stream's first.
  std::uint64_t calibration_mismatches = 0;
  // The server (gRPC peer, e.g. "ipv4:127.0.0.1:50051") that answered each
  // call of the stream, in order: one entry, more after failovers, none if
  // no result arrived.
  std::vector<std::string> servers;
  grpc::Status final_status;
  Status source_status;  // the FrameSource's error, if it failed
  double elapsed_s = 0;  // first send to last result
};

// Name of a google.rpc code ("INVALID_ARGUMENT"); "CODE_<n>" if unknown.
std::string RpcCodeName(int code);

// Runs one stream to completion (all frames sent and answered, stop, the
// deadline, or a stream error the failover options do not recover).
StreamRunReport RunReconstructStream(
    tof::v1::Reconstruction::StubInterface& stub,
    const tof::v1::StreamConfig& config,
    const FrameSource& source,
    const ResultSink& sink,
    const StreamRunOptions& options);

}  // namespace tof::client
