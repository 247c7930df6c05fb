#include "tof/decode.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>
#include <utility>

#include "short_number.h"

namespace tof {

StatusOr<FrameDecoder> FrameDecoder::Create(const MosaicTile& tile,
                                            const FrequencyPlan& plan) {
  TOF_RETURN_IF_ERROR(tile.Validate(plan));
  FrameDecoder d;
  d.tile_height_ = tile.height();
  d.tile_width_ = tile.width();
  const int n = plan.size();
  d.index_of_entry_.resize(tile.subpixel_count());
  std::vector<int> multiplicity(n, 0);
  for (int i = 0; i < tile.subpixel_count(); ++i) {
    d.index_of_entry_[i] = plan.IndexOf(tile.harmonics()[i]);
    ++multiplicity[d.index_of_entry_[i]];
  }
  d.weight_.resize(n);
  d.one_subpixel_per_harmonic_ = true;
  for (int k = 0; k < n; ++k) {
    d.weight_[k] = 1.0 / multiplicity[k];
    d.one_subpixel_per_harmonic_ =
        d.one_subpixel_per_harmonic_ && multiplicity[k] == 1;
  }
  return d;
}

Status FrameDecoder::CheckFrame(const RawFrameView& frame) const {
  if (frame.rows <= 0 || frame.cols <= 0 || frame.rows % tile_height_ != 0 ||
      frame.cols % tile_width_ != 0) {
    return InvalidArgument("frame: " + std::to_string(frame.rows) + "x" +
                           std::to_string(frame.cols) +
                           " subpixels is not a positive multiple of the " +
                           std::to_string(tile_height_) + "x" +
                           std::to_string(tile_width_) + " mosaic tile");
  }
  if (frame.sample_kinds() > 1) {
    std::string kinds;
    for (auto [present, name] :
         {std::pair{!frame.samples.empty(), "float32 samples"},
          std::pair{frame.has_codes(), "uint16 codes"},
          std::pair{frame.has_signed_codes(), "int16 codes"}}) {
      if (present) kinds += (kinds.empty() ? "" : " and ") + std::string(name);
    }
    return InvalidArgument(std::string("frame: holds ") +
                           (frame.sample_kinds() == 2 ? "both " : "") + kinds +
                           "; a frame carries one kind of samples");
  }
  if (frame.has_codes() && frame.layout != SampleLayout::kFourTap) {
    return InvalidArgument(
        "frame: uint16 ADC codes need the four-tap layout (differential "
        "samples are signed)");
  }
  if (frame.has_signed_codes() && frame.layout != SampleLayout::kDifferential) {
    return InvalidArgument(
        "frame: int16 ADC codes need the differential layout (four-tap "
        "samples are unsigned uint16 codes)");
  }
  const int spp = SamplesPerSubpixel(frame.layout);
  const std::size_t expected =
      static_cast<std::size_t>(frame.rows) * frame.cols * spp;
  if (frame.sample_count() != expected) {
    return InvalidArgument("frame: expected " + std::to_string(expected) +
                           " samples (" + std::to_string(frame.rows) + " x " +
                           std::to_string(frame.cols) + " x " +
                           std::to_string(spp) + "), got " +
                           std::to_string(frame.sample_count()));
  }
  return Status::Ok();
}

namespace {

// Why the phasor component (re, im) of the subpixel at (row, col) was
// refused; out of the decode loop, which only compares.
[[gnu::cold]] [[gnu::noinline]] Status SampleError(double re,
                                                   double im,
                                                   int row,
                                                   int col) {
  const std::string where = " at subpixel row " + std::to_string(row) +
                            ", column " + std::to_string(col);
  if (!std::isfinite(re) || !std::isfinite(im)) {
    return InvalidArgument("frame: non-finite sample (NaN or Inf)" + where);
  }
  return InvalidArgument(
      "frame: sample out of range" + where + ": a tap difference of " +
      internal::ShortNumber(std::max(std::fabs(re), std::fabs(im))) +
      ", beyond the " + internal::ShortNumber(kMaxPhasorComponent) +
      " the outputs can represent");
}

}  // namespace

template <typename Sample, bool kFourTap>
Status FrameDecoder::DecodeSamples(const RawFrameView& frame,
                                   const Sample* samples,
                                   int first,
                                   Eigen::Ref<PhasorMatrix> out) const {
  constexpr int spp = kFourTap ? 4 : 2;
  const int macro_cols = frame.cols / tile_width_;
  const int* index = index_of_entry_.data();
  const double* weight = weight_.data();
  const std::size_t row_stride = static_cast<std::size_t>(frame.cols) * spp;
  const bool sum = !one_subpixel_per_harmonic_;
  if (sum) out.setZero();
  // Macro-pixel (mr, mc) of output column p, advanced without a division.
  int mr = first / macro_cols;
  int mc = first % macro_cols;
  for (int p = 0; p < out.cols(); ++p) {
    Complex* x = out.col(p).data();
    const Sample* tile =
        samples + static_cast<std::size_t>(mr) * tile_height_ * row_stride +
        static_cast<std::size_t>(mc) * tile_width_ * spp;
    for (int tr = 0; tr < tile_height_; ++tr) {
      const Sample* v = tile + tr * row_stride;
      for (int tc = 0; tc < tile_width_; ++tc, v += spp) {
        double re, im;
        if constexpr (kFourTap) {
          // X = (m(0) - m(pi)) + j (m(3pi/2) - m(pi/2))
          re = static_cast<double>(v[0]) - v[1];
          im = static_cast<double>(v[3]) - v[2];
        } else {
          // d1 = m(0) - m(pi), d2 = m(pi/2) - m(3pi/2)  ->  X = d1 - j d2
          re = v[0];
          im = -static_cast<double>(v[1]);
        }
        // Integer ADC codes are finite and in range by construction. One
        // compare (a NaN or Inf component fails it too).
        if (std::is_floating_point_v<Sample> &&
            !(std::fabs(re) + std::fabs(im) <= kMaxPhasorComponent)) {
          return SampleError(
              re, im, mr * tile_height_ + tr, mc * tile_width_ + tc);
        }
        const int entry = tr * tile_width_ + tc;
        const int k = index[entry];
        if (sum) {
          x[k] += Complex(re * weight[k], im * weight[k]);
        } else {
          x[k] = Complex(re, im);
        }
      }
    }
    if (++mc == macro_cols) {
      mc = 0;
      ++mr;
    }
  }
  return Status::Ok();
}

Status FrameDecoder::DecodeRange(const RawFrameView& frame,
                                 int first,
                                 Eigen::Ref<PhasorMatrix> out) const {
  if (frame.has_codes()) {
    return DecodeSamples<std::uint16_t, true>(
        frame, frame.codes.data(), first, out);
  }
  if (frame.has_signed_codes()) {
    return DecodeSamples<std::int16_t, false>(
        frame, frame.signed_codes.data(), first, out);
  }
  return frame.layout == SampleLayout::kFourTap
             ? DecodeSamples<float, true>(
                   frame, frame.samples.data(), first, out)
             : DecodeSamples<float, false>(
                   frame, frame.samples.data(), first, out);
}

StatusOr<PhasorCube> Decode(const RawFrameView& frame,
                            const MosaicTile& tile,
                            const FrequencyPlan& plan) {
  StatusOr<FrameDecoder> decoder = FrameDecoder::Create(tile, plan);
  if (!decoder.ok()) return decoder.status();
  TOF_RETURN_IF_ERROR(decoder->CheckFrame(frame));
  PhasorCube cube;
  cube.rows = frame.rows / tile.height();
  cube.cols = frame.cols / tile.width();
  cube.data.resize(plan.size(), cube.pixel_count());
  TOF_RETURN_IF_ERROR(decoder->DecodeRange(frame, 0, cube.data));
  return cube;
}

}  // namespace tof
