#include "tof/wire/raw_frame_codec.h"

#include <bit>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "tof/wire/array_codec.h"

namespace tof::wire {
namespace {

// Points *view at the array's elements: straight into its bytes (zero
// copy) on a little-endian host when they are aligned for T, else into
// *copy, unpacked (and checked) by `unpack`.
template <typename T>
Status ViewOrCopy(const v1::Array& array,
                  const std::string& name,
                  StatusOr<TypedArray<T>> (*unpack)(const v1::Array&,
                                                    std::string_view,
                                                    int),
                  std::vector<T>* copy,
                  std::span<const T>* view) {
  const std::string& bytes = array.data();
  const bool aligned =
      reinterpret_cast<std::uintptr_t>(bytes.data()) % sizeof(T) == 0;
  if (std::endian::native == std::endian::little && aligned) {
    *view = std::span<const T>(reinterpret_cast<const T*>(bytes.data()),
                               bytes.size() / sizeof(T));
    return Status::Ok();
  }
  StatusOr<TypedArray<T>> unpacked = unpack(array, name, 3);
  if (!unpacked.ok()) return unpacked.status();
  *copy = std::move(unpacked->values);
  *view = std::span<const T>(*copy);
  return Status::Ok();
}

}  // namespace

StatusOr<DecodedRawFrame> RawFrameFromProto(const v1::RawFrame& frame,
                                            const FrameGeometry& geometry,
                                            std::string_view field) {
  const std::string name = std::string(field) + ".samples";
  const v1::DType dtype = frame.samples().dtype();
  const bool codes = dtype == v1::DTYPE_UINT16;
  const bool signed_codes = dtype == v1::DTYPE_INT16;
  if (!codes && !signed_codes && dtype != v1::DTYPE_FLOAT32) {
    return InvalidArgument(name +
                           ": expected dtype FLOAT32 (or UINT16 / "
                           "INT16 ADC codes), got " +
                           DTypeName(dtype));
  }
  if (codes && geometry.layout != SampleLayout::kFourTap) {
    return InvalidArgument(name +
                           ": UINT16 codes need the FOUR_TAP layout "
                           "(differential samples are signed)");
  }
  if (signed_codes && geometry.layout != SampleLayout::kDifferential) {
    return InvalidArgument(name +
                           ": INT16 codes need the DIFFERENTIAL "
                           "layout (four-tap samples are UINT16 codes)");
  }
  StatusOr<Shape> shape = CheckArray(frame.samples(), dtype, 3, name);
  if (!shape.ok()) return shape.status();
  const Shape expected = {
      static_cast<std::uint64_t>(geometry.rows),
      static_cast<std::uint64_t>(geometry.cols),
      static_cast<std::uint64_t>(SamplesPerSubpixel(geometry.layout))};
  TOF_RETURN_IF_ERROR(CheckShape(*shape, expected, name));

  DecodedRawFrame out;
  out.frame_id_ = frame.frame_id();
  out.capture_time_ns_ = frame.capture_time_ns();
  out.view_.rows = geometry.rows;
  out.view_.cols = geometry.cols;
  out.view_.layout = geometry.layout;
  Status attached = codes ? ViewOrCopy<std::uint16_t>(frame.samples(),
                                                      name,
                                                      UnpackUint16,
                                                      &out.codes_copy_,
                                                      &out.view_.codes)
                    : signed_codes
                        ? ViewOrCopy<std::int16_t>(frame.samples(),
                                                   name,
                                                   UnpackInt16,
                                                   &out.signed_codes_copy_,
                                                   &out.view_.signed_codes)
                        : ViewOrCopy<float>(frame.samples(),
                                            name,
                                            UnpackFloat32,
                                            &out.copy_,
                                            &out.view_.samples);
  if (!attached.ok()) return attached;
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
    return InvalidArgument(
        "frame.samples: the view holds more than one kind "
        "of samples");
  }
  if (view.has_codes() && view.layout != SampleLayout::kFourTap) {
    return InvalidArgument(
        "frame.samples: uint16 codes need the four-tap "
        "layout (differential samples are signed)");
  }
  if (view.has_signed_codes() && view.layout != SampleLayout::kDifferential) {
    return InvalidArgument(
        "frame.samples: int16 codes need the differential "
        "layout (four-tap samples are unsigned)");
  }
  const Shape shape = {
      static_cast<std::uint64_t>(view.rows),
      static_cast<std::uint64_t>(view.cols),
      static_cast<std::uint64_t>(SamplesPerSubpixel(view.layout))};
  v1::Array samples;
  Status packed = view.has_codes() ? PackUint16(view.codes, shape, &samples)
                  : view.has_signed_codes()
                      ? PackInt16(view.signed_codes, shape, &samples)
                      : PackFloat32(view.samples, shape, &samples);
  if (!packed.ok())
    return InvalidArgument("frame.samples: " + packed.message());
  out->set_frame_id(frame_id);
  out->set_capture_time_ns(capture_time_ns);
  *out->mutable_samples() = std::move(samples);
  return Status::Ok();
}

}  // namespace tof::wire
