// Fuzz target reconstruct_frame: one unary tof.v1 ReconstructFrame call, as
// ReconstructionService::ReconstructFrame handles it.
//
// Input: the serialized tof.v1.ReconstructFrameRequest. Parsed by the
// server's ParseRequest; without a config the call fails; else OpenSession
// with the default server limits and ProcessFrame on the worker pool.
// Frames of configs over the caps in fuzz_limits.h are not run.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "reconstruction_harness.h"
#include "tof/v1/reconstruction.pb.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  using tof::fuzz::ReconstructionHarness;
  const ReconstructionHarness& harness = ReconstructionHarness::Get();
  tof::v1::ReconstructFrameRequest request;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  if (!harness.Parse(bytes, "ReconstructFrameRequest", &request).empty() ||
      !request.has_config()) {
    return 0;
  }
  tof::server::Session session;
  if (!harness.Open(request.config(), &session).ok()) return 0;
  if (!ReconstructionHarness::WithinFuzzCaps(session)) return 0;
  harness.Run(session, request.frame(), /*on_pool=*/true);
  return 0;
}
