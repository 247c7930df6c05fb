#pragma once
// The macro-pixel layout: a tile of height x width subpixels, each demodulating
// at one harmonic l of the base frequency. The tile repeats over the sensor;
// one tile is one macro-pixel. Layout is data: 4x4 with l = 1..16 in row-major
// order by default, but any permutation and any tile shape is allowed.

#include <vector>

#include "tof/frequency_plan.h"
#include "tof/status.h"

namespace tof {

class MosaicTile final {
 public:
  // 4x4, entry (r, c) demodulates harmonic l = 4 r + c + 1.
  static MosaicTile Default();
  // Row-major harmonic index per subpixel; height, width >= 1 and
  // harmonics.size() == height * width, every entry >= 1.
  static StatusOr<MosaicTile> Create(int height,
                                     int width,
                                     std::vector<int> harmonics);
  // A tile for a plan of N harmonics laid out row-major in a tile of
  // height x width (height * width must equal N).
  static StatusOr<MosaicTile> ForPlan(const FrequencyPlan& plan,
                                      int height,
                                      int width);

  int height() const { return height_; }
  int width() const { return width_; }
  int subpixel_count() const { return height_ * width_; }
  // Harmonic demodulated by subpixel (r, c) of the tile.
  int harmonic_at(int r, int c) const { return harmonics_[r * width_ + c]; }
  const std::vector<int>& harmonics() const { return harmonics_; }

  // OK when every tile entry is in the plan and every plan harmonic appears
  // in the tile at least once (repeated entries are averaged by Decode).
  // The error names the uncovered or unknown harmonic.
  Status Validate(const FrequencyPlan& plan) const;

  bool operator==(const MosaicTile&) const = default;

 private:
  MosaicTile(int h, int w, std::vector<int> harmonics)
      : height_(h), width_(w), harmonics_(std::move(harmonics)) {}
  int height_;
  int width_;
  std::vector<int> harmonics_;
};

}  // namespace tof
