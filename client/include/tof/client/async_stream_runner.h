#pragma once
// Many Reconstruct streams driven by the calling thread alone, through one
// grpc::CompletionQueue: no thread per stream, no hand-offs between threads.
// Each stream is a small state machine (start, config, frames, half-close,
// final status) with at most one write and one read outstanding; its
// semantics are those of RunReconstructStream (stream_runner.h) per stream.

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "tof/client/stream_runner.h"
#include "tof/status.h"
#include "tof/v1/reconstruction.grpc.pb.h"

namespace tof::client {

// Produces request `index` (0-based) of one stream: a frame, its frame_id
// set. It is asked for when the frame can go out at once (the stream's
// previous write has completed, its window has room and its time t_i has
// come), so a paced stream learns that it has no more frames at t_N. The
// request is the source's and must stay valid and unchanged until that
// stream asks for its next request or the run returns; a source may thus
// rewrite one request in place (e.g. frame_id and capture_time_ns of a
// prebuilt frame). nullptr = no more frames; an error stops that stream's
// sending (the results of frames already sent are still read).
using RequestSource =
    std::function<StatusOr<const tof::v1::ReconstructRequest*>(
        std::uint64_t index)>;

// A RequestSource on top of a FrameSource: each frame is produced into one
// request that the returned source owns (no copy beyond the FrameSource's).
RequestSource RequestsFromFrames(FrameSource frames);

// Runs one stream per source to completion (all frames sent and answered,
// stop, the deadline, or a stream error) and returns one report per source,
// in order. `sinks` is empty (no sinks) or holds one per source (an empty
// std::function = none); sinks are called on the calling thread. `options`
// apply to every stream: rate_hz paces each stream on its own schedule,
// max_in_flight bounds each stream's window, deadline_s is each stream's
// deadline, and `stop` is checked before each frame and about every 25 ms,
// so that a stream idle on its window or its schedule also stops sending
// (and half-closes; results of frames already sent are still awaited).
std::vector<StreamRunReport> RunReconstructStreamsAsync(
    tof::v1::Reconstruction::StubInterface& stub,
    const tof::v1::StreamConfig& config,
    std::span<const RequestSource> sources,
    std::span<const ResultSink> sinks,
    const StreamRunOptions& options);

}  // namespace tof::client
