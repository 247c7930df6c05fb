#include "tof/wire/raw_frame_codec.h"

#include <bit>
#include <cstring>

#include "tof/wire/array_codec.h"

namespace tof::wire {

StatusOr<DecodedRawFrame> RawFrameFromProto(const v1::RawFrame& frame,
                                            const FrameGeometry& geometry,
                                            std::string_view field) {
  const std::string name = std::string(field) + ".samples";
  const v1::DType dtype = frame.samples().dtype();
  const bool codes = dtype == v1::DTYPE_UINT16;
  const bool signed_codes = dtype == v1::DTYPE_INT16;
  if (!codes && !signed_codes && dtype != v1::DTYPE_FLOAT32) {
    return InvalidArgument(name + ": expected dtype FLOAT32 (or UINT16 / "
                           "INT16 ADC codes), got " + DTypeName(dtype));
  }
  if (codes && geometry.layout != SampleLayout::kFourTap) {
    return InvalidArgument(name + ": UINT16 codes need the FOUR_TAP layout "
                           "(differential samples are signed)");
  }
  if (signed_codes && geometry.layout != SampleLayout::kDifferential) {
    return InvalidArgument(name + ": INT16 codes need the DIFFERENTIAL "
                           "layout (four-tap samples are UINT16 codes)");
  }
  StatusOr<Shape> shape = CheckArray(frame.samples(), dtype, 3, name);
  if (!shape.ok()) return shape.status();
  const Shape expected = {static_cast<std::uint64_t>(geometry.rows),
                          static_cast<std::uint64_t>(geometry.cols),
                          static_cast<std::uint64_t>(
                              SamplesPerSubpixel(geometry.layout))};
  TOF_RETURN_IF_ERROR(CheckShape(*shape, expected, name));

  DecodedRawFrame out;
  out.frame_id_ = frame.frame_id();
  out.capture_time_ns_ = frame.capture_time_ns();
  out.view_.rows = geometry.rows;
  out.view_.cols = geometry.cols;
  out.view_.layout = geometry.layout;
  const std::string& bytes = frame.samples().data();
  const std::size_t itemsize =
      codes || signed_codes ? sizeof(std::uint16_t) : sizeof(float);
  const std::size_t count = bytes.size() / itemsize;
  // Zero copy: a view straight into the message's bytes.
  const bool aligned =
      reinterpret_cast<std::uintptr_t>(bytes.data()) % itemsize == 0;
  if (std::endian::native == std::endian::little && aligned) {
    if (codes) {
      out.view_.codes = std::span<const std::uint16_t>(
          reinterpret_cast<const std::uint16_t*>(bytes.data()), count);
    } else if (signed_codes) {
      out.view_.signed_codes = std::span<const std::int16_t>(
          reinterpret_cast<const std::int16_t*>(bytes.data()), count);
    } else {
      out.view_.samples = std::span<const float>(
          reinterpret_cast<const float*>(bytes.data()), count);
    }
    return out;
  }
  if (codes) {
    StatusOr<TypedArray<std::uint16_t>> copy =
        UnpackUint16(frame.samples(), name, 3);
    if (!copy.ok()) return copy.status();
    out.codes_copy_ = std::move(copy->values);
    out.view_.codes = std::span<const std::uint16_t>(out.codes_copy_);
    return out;
  }
  if (signed_codes) {
    StatusOr<TypedArray<std::int16_t>> copy =
        UnpackInt16(frame.samples(), name, 3);
    if (!copy.ok()) return copy.status();
    out.signed_codes_copy_ = std::move(copy->values);
    out.view_.signed_codes = std::span<const std::int16_t>(out.signed_codes_copy_);
    return out;
  }
  StatusOr<TypedArray<float>> copy = UnpackFloat32(frame.samples(), name, 3);
  if (!copy.ok()) return copy.status();
  out.copy_ = std::move(copy->values);
  out.view_.samples = std::span<const float>(out.copy_);
  return out;
}

Status RawFrameToProto(const RawFrameView& view,
                       std::uint64_t frame_id,
                       std::int64_t capture_time_ns,
                       v1::RawFrame* out) {
  if (view.rows < 0 || view.cols < 0) {
    return InvalidArgument("frame: negative rows or cols");
  }
  if (view.sample_kinds() > 1) {
    return InvalidArgument("frame.samples: the view holds more than one kind "
                           "of samples");
  }
  if (view.has_codes() && view.layout != SampleLayout::kFourTap) {
    return InvalidArgument("frame.samples: uint16 codes need the four-tap "
                           "layout (differential samples are signed)");
  }
  if (view.has_signed_codes() && view.layout != SampleLayout::kDifferential) {
    return InvalidArgument("frame.samples: int16 codes need the differential "
                           "layout (four-tap samples are unsigned)");
  }
  const Shape shape = {static_cast<std::uint64_t>(view.rows),
                       static_cast<std::uint64_t>(view.cols),
                       static_cast<std::uint64_t>(
                           SamplesPerSubpixel(view.layout))};
  v1::Array samples;
  Status packed =
      view.has_codes()          ? PackUint16(view.codes, shape, &samples)
      : view.has_signed_codes() ? PackInt16(view.signed_codes, shape, &samples)
                                : PackFloat32(view.samples, shape, &samples);
  if (!packed.ok()) return InvalidArgument("frame.samples: " + packed.message());
  out->set_frame_id(frame_id);
  out->set_capture_time_ns(capture_time_ns);
  *out->mutable_samples() = std::move(samples);
  return Status::Ok();
}

}  // namespace tof::wire
