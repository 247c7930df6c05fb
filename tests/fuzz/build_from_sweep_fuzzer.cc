// Fuzz target build_from_sweep: a tof.v1.BuildFromSweepRequest as the
// BuildFromSweep RPC handles it before storing the result.
//
// Input: the serialized request. Parsed as the server does (ParseRequest),
// then server::CalibrationFromSweep (eq. 19 / 21), then the validation
// CalibrationStore::Put applies to what it built (wire::CalibrationFromProto).
// The sweep's size is bounded by libFuzzer's -max_len (fuzz.sh), as the
// server's is by --max-message-bytes and the write token.

#include <grpcpp/grpcpp.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "tof/server/calibration_service.h"
#include "tof/server/raw_messages.h"
#include "tof/v1/calibration.pb.h"
#include "tof/wire/calibration_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  grpc::Slice slice(data, size);
  grpc::ByteBuffer buffer(&slice, 1);
  tof::v1::BuildFromSweepRequest request;
  if (!tof::server::ParseRequest(&buffer, "BuildFromSweepRequest", &request)
           .empty()) {
    return 0;
  }
  tof::v1::Calibration built;
  if (!tof::server::CalibrationFromSweep(request, &built).ok()) return 0;
  (void)tof::wire::CalibrationFromProto(built);
  return 0;
}
