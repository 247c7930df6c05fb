// Fuzz target reconstruct_stream: the requests of one tof.v1 Reconstruct
// stream, as the server's ReconstructStream reactor handles them.
//
// Input: length-delimited tof.v1.ReconstructRequest messages (the layout of
// a `tof-client record` file). Each message is parsed by the server's
// ParseRequest; the first must carry the config (OpenSession with the
// default server limits), every later one a frame (ProcessFrame, on the
// calling thread or the pool as the server decides by frame size). A second
// config or a first message without one ends the stream, as in the server.
// Frames of configs over the caps in fuzz_limits.h are parsed, not run.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "delimited_messages.h"
#include "fuzz_limits.h"
#include "reconstruction_harness.h"
#include "tof/v1/reconstruction.pb.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  using tof::fuzz::ReconstructionHarness;
  const ReconstructionHarness& harness = ReconstructionHarness::Get();
  bool complete = false;
  const std::vector<std::string_view> messages =
      tof::fuzz::SplitDelimited({reinterpret_cast<const char*>(data), size},
                                tof::fuzz::kMaxFuzzMessageBytes,
                                &complete);
  if (messages.empty()) return 0;

  tof::v1::ReconstructRequest request;
  if (!harness.Parse(messages[0], "ReconstructRequest", &request).empty() ||
      !request.has_config()) {
    return 0;
  }
  tof::server::Session session;
  if (!harness.Open(request.config(), &session).ok()) return 0;
  const bool run = ReconstructionHarness::WithinFuzzCaps(session);
  const std::size_t subpixels =
      static_cast<std::size_t>(session.settings.geometry.rows) *
      static_cast<std::size_t>(session.settings.geometry.cols);
  const bool on_pool = subpixels > harness.inline_frame_subpixels();

  int frames_run = 0;
  for (std::size_t i = 1; i < messages.size(); ++i) {
    const std::string error =
        harness.Parse(messages[i], "ReconstructRequest", &request);
    if (error.empty() && request.has_config()) break;  // the stream ends
    // A request that does not parse, or carries no frame, is answered with
    // an error result for that frame; neither reaches the pipeline.
    if (!error.empty() || !request.has_frame()) continue;
    if (!run || frames_run >= tof::fuzz::kMaxFuzzFramesRun) continue;
    harness.Run(session, request.frame(), on_pool);
    ++frames_run;
  }
  return 0;
}
