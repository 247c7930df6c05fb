#pragma once
// The server half of the Reconstruction service without gRPC's transport,
// for the reconstruct_stream and reconstruct_frame fuzz targets: requests
// are parsed from bytes by the server's own ParseRequest, sessions opened by
// OpenSession with the limits of a tof-server started with default flags,
// frames reconstructed by ProcessFrame and results serialised by
// SerializeResponse, as reconstruction_service.cc does.
//
// The calibration store (a directory store in a temporary directory, removed
// at exit) holds two calibrations built from synthetic sweeps, both with IRF
// gains, SC and PDF-SC matrices:
//   kDefaultPlanCalibrationId  the default plan (4 MHz, l = 1..16)
//   kSmallPlanCalibrationId    4 MHz, l = 1..4 (a 2 x 2 tile)
//
// With TOF_FUZZ_VERBOSE set in the environment, Open and Run print to stderr
// why a session was refused or left unrun and each frame's status, for
// checking what an input reaches.

#include <google/protobuf/message.h>
#include <grpcpp/support/status.h>

#include <memory>
#include <string>
#include <string_view>

#include "tof/server/session.h"
#include "tof/v1/reconstruction.pb.h"

namespace tof::fuzz {

inline constexpr char kDefaultPlanCalibrationId[] = "fuzz-default";
inline constexpr char kSmallPlanCalibrationId[] = "fuzz-small";

class ReconstructionHarness final {
 public:
  // The process-wide harness, built on first use (store, calibrations, a
  // two-thread worker pool). Aborts if the store cannot be set up.
  static ReconstructionHarness& Get();

  // ParseRequest over a gRPC byte buffer holding `bytes`: "" on success,
  // else the server's error text (the message is then cleared).
  std::string Parse(std::string_view bytes,
                    std::string_view type_name,
                    google::protobuf::Message* message) const;

  // OpenSession against the store with the default server limits.
  grpc::Status Open(const v1::StreamConfig& config,
                    server::Session* session) const;

  // True when a frame of `session` is within the caps of fuzz_limits.h.
  static bool WithinFuzzCaps(const server::Session& session);

  // ProcessFrame on the pool (on_pool, as the unary call and large stream
  // frames run) or on the calling thread (small stream frames), then
  // SerializeResponse. Aborts when the result breaks its contract: status 0
  // with arrays that do not unpack to [max_paths][macro_rows][macro_cols]
  // (path_count and quality [macro_rows][macro_cols]), or an error without
  // a message.
  void Run(const server::Session& session,
           const v1::RawFrame& frame,
           bool on_pool) const;

  // Subpixels up to which the server runs a stream's frame on the gRPC
  // thread (InlineFrameSubpixels for the harness's pool).
  std::size_t inline_frame_subpixels() const { return inline_subpixels_; }

  ~ReconstructionHarness();

 private:
  ReconstructionHarness();
  struct State;
  std::unique_ptr<State> state_;
  std::size_t inline_subpixels_ = 0;
};

}  // namespace tof::fuzz
