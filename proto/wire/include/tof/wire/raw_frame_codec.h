#pragma once
// tof.v1.RawFrame <-> tof::RawFrameView.
//
// On the wire, samples are float32 [rows][cols][samples per subpixel]
// (4 for FOUR_TAP, 2 for DIFFERENTIAL), row-major, little-endian; or ADC
// codes of the same shape (half the bytes): uint16 for FOUR_TAP, int16 for
// DIFFERENTIAL.

#include <cstdint>
#include <string_view>
#include <vector>

#include "tof/raw_frame.h"
#include "tof/status.h"
#include "tof/v1/reconstruction.pb.h"
#include "tof/wire/stream_config.h"

namespace tof::wire {

// A decoded frame. view() points either straight into the proto's bytes
// (zero_copy(): the host is little-endian and the bytes are float-aligned)
// or into a private copy. In the zero-copy case the RawFrame the view came
// from must outlive every use of view(). Moving a DecodedRawFrame keeps the
// view valid.
class DecodedRawFrame final {
 public:
  const RawFrameView& view() const { return view_; }
  bool zero_copy() const {
    return copy_.empty() && codes_copy_.empty() && signed_codes_copy_.empty() &&
           view_.sample_count() > 0;
  }
  std::uint64_t frame_id() const { return frame_id_; }
  std::int64_t capture_time_ns() const { return capture_time_ns_; }

 private:
  friend StatusOr<DecodedRawFrame> RawFrameFromProto(const v1::RawFrame&,
                                                     const FrameGeometry&,
                                                     std::string_view);
  std::vector<float> copy_;
  std::vector<std::uint16_t> codes_copy_;
  std::vector<std::int16_t> signed_codes_copy_;
  RawFrameView view_;
  std::uint64_t frame_id_ = 0;
  std::int64_t capture_time_ns_ = 0;
};

// Validates frame.samples against the stream's geometry (dtype FLOAT32,
// UINT16 with the four-tap layout or INT16 with the differential layout;
// shape [rows][cols][SamplesPerSubpixel(layout)], byte size) and returns a
// view on it (view().samples, view().codes or view().signed_codes). Errors
// (INVALID_ARGUMENT) name "<field>.samples". Sample values are not inspected
// here (Decode rejects NaN/Inf).
StatusOr<DecodedRawFrame> RawFrameFromProto(const v1::RawFrame& frame,
                                            const FrameGeometry& geometry,
                                            std::string_view field = "frame");

// Builds a RawFrame from a view (shape from view.rows, view.cols and the
// layout; float32, uint16 or int16 as the view holds samples, codes or
// signed codes). INVALID_ARGUMENT when the sample count does not match, the
// view holds more than one kind, or codes do not fit the layout.
Status RawFrameToProto(const RawFrameView& view,
                       std::uint64_t frame_id,
                       std::int64_t capture_time_ns,
                       v1::RawFrame* out);

}  // namespace tof::wire
