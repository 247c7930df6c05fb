#pragma once
// Four-bucket decode of a raw frame into a phasor cube (paper eq. 12).

#include <vector>

#include "tof/frequency_plan.h"
#include "tof/mosaic_tile.h"
#include "tof/phasor_cube.h"
#include "tof/raw_frame.h"
#include "tof/status.h"

namespace tof {

// The largest |re| + |im| a subpixel's decoded float32 phasor (tap
// differences, in the samples' units) may have. Beyond it the pipeline's
// outputs could overflow float32: with a compensation gain of up to 1e12
// (kMaxCompensationGain) and 16 coefficients summed, 1e24 stays below
// FLT_MAX (3.4e38). ADC codes are at most 65535.
inline constexpr double kMaxPhasorComponent = 1e24;

// Decoding prepared once for a tile and plan. It decodes any range of
// macro-pixels, so a frame can be decoded block by block on a worker pool,
// straight into the estimator's input, without a whole-frame cube.
class FrameDecoder final {
 public:
  // Errors: the tile does not cover the plan (MosaicTile::Validate).
  static StatusOr<FrameDecoder> Create(const MosaicTile& tile,
                                       const FrequencyPlan& plan);

  // Errors (INVALID_ARGUMENT) when rows/cols are not positive multiples of
  // the tile size, the sample count is not
  // rows * cols * SamplesPerSubpixel(layout), the frame holds more than one
  // kind of samples, uint16 codes come with the differential layout, or
  // int16 codes with the four-tap layout.
  Status CheckFrame(const RawFrameView& frame) const;

  // Decodes macro-pixels first, first + 1, ..., first + out.cols() - 1
  // (row-major macro-pixel order) of a frame that passed CheckFrame into the
  // columns of `out` (plan.size() rows). Error (INVALID_ARGUMENT): a sample
  // is NaN/Inf, or a subpixel's phasor beyond kMaxPhasorComponent (the
  // message gives its subpixel row and column).
  Status DecodeRange(const RawFrameView& frame,
                     int first,
                     Eigen::Ref<PhasorMatrix> out) const;

  int frequency_count() const { return static_cast<int>(weight_.size()); }
  int tile_height() const { return tile_height_; }
  int tile_width() const { return tile_width_; }

 private:
  FrameDecoder() = default;
  // Sample: float, std::uint16_t (four-tap) or std::int16_t (differential);
  // kFourTap: frame.layout is kFourTap.
  template <typename Sample, bool kFourTap>
  Status DecodeSamples(const RawFrameView& frame,
                       const Sample* samples,
                       int first,
                       Eigen::Ref<PhasorMatrix> out) const;
  int tile_height_ = 0;
  int tile_width_ = 0;
  std::vector<int> index_of_entry_;  // tile entry -> plan index
  std::vector<double> weight_;       // 1 / subpixels per harmonic
  // Every harmonic on exactly one subpixel of the tile (the sensor's 4 x 4
  // tile of 16 harmonics): each coefficient is one subpixel's phasor,
  // stored without the zero fill and the weighted sum.
  bool one_subpixel_per_harmonic_ = false;
};

// Decodes `frame` with the repeating `tile` into one X_l vector per
// macro-pixel, ordered as `plan`. Subpixels of a tile that demodulate the same
// harmonic are averaged. Errors: those of FrameDecoder (Create, CheckFrame,
// DecodeRange).
StatusOr<PhasorCube> Decode(const RawFrameView& frame,
                            const MosaicTile& tile,
                            const FrequencyPlan& plan);

}  // namespace tof
