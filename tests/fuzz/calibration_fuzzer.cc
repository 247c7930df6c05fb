// Fuzz target calibration: a tof.v1.Calibration as PutCalibration receives
// it and as the directory store reads a stored file back.
//
// Input: the serialized tof.v1.Calibration. Runs ValidateCalibrationId and
// wire::CalibrationFromProto (Put's validation and conversion), then
// server::DecodeStoredCalibration over the same bytes under the id and
// version they hold (the store's load path). Aborts if a calibration that
// converted does not convert again after CalibrationToProto (the stored
// form must read back), or if the two paths disagree.

#include <string>

#include "fuzz_input.h"
#include "tof/server/calibration_store.h"
#include "tof/v1/calibration.pb.h"
#include "tof/wire/calibration_codec.h"

namespace {

[[noreturn]] void Fail(const std::string& what) {
  tof::fuzz::FuzzFailure("calibration_fuzzer", what);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  tof::v1::Calibration calibration;
  if (!calibration.ParseFromString(bytes)) return 0;
  (void)tof::wire::ValidateCalibrationId(calibration.id(), "calibration.id");
  tof::StatusOr<tof::CalibrationData> converted =
      tof::wire::CalibrationFromProto(calibration);

  tof::server::CalibrationStore::Entry entry;
  const grpc::Status decoded = tof::server::DecodeStoredCalibration(
      bytes, calibration.id(), calibration.version(), &entry);
  if (decoded.ok() != converted.ok()) {
    Fail("DecodeStoredCalibration " +
         std::string(decoded.ok() ? "accepted" : "refused") +
         " what CalibrationFromProto " +
         (converted.ok() ? "accepted" : "refused"));
  }
  if (!converted.ok()) return 0;

  tof::v1::Calibration stored;
  tof::wire::CalibrationToProto(*converted, &stored);
  tof::StatusOr<tof::CalibrationData> again =
      tof::wire::CalibrationFromProto(stored);
  if (!again.ok()) {
    Fail("a converted calibration does not read back: " +
         again.status().message());
  }
  if (!(again->plan == converted->plan) ||
      again->irf_gains != converted->irf_gains ||
      again->compensation != converted->compensation ||
      again->pdf_compensation != converted->pdf_compensation ||
      again->depth_pdf_m != converted->depth_pdf_m ||
      again->depth_pdf != converted->depth_pdf) {
    Fail("a converted calibration reads back different");
  }
  return 0;
}
