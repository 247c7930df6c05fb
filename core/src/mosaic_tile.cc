#include "tof/mosaic_tile.h"

#include <algorithm>
#include <numeric>
#include <string>

namespace tof {

MosaicTile MosaicTile::Default() {
  std::vector<int> harmonics(16);
  std::iota(harmonics.begin(), harmonics.end(), 1);
  return MosaicTile(4, 4, std::move(harmonics));
}

StatusOr<MosaicTile> MosaicTile::Create(int height,
                                        int width,
                                        std::vector<int> harmonics) {
  if (height < 1 || width < 1) {
    return InvalidArgument("mosaic tile: size " + std::to_string(height) + "x" +
                           std::to_string(width) + " must be at least 1x1");
  }
  if (static_cast<long>(harmonics.size()) !=
      static_cast<long>(height) * width) {
    return InvalidArgument(
        "mosaic tile: " + std::to_string(height) + "x" + std::to_string(width) +
        " tile needs " + std::to_string(height * width) +
        " harmonic entries, got " + std::to_string(harmonics.size()));
  }
  for (std::size_t i = 0; i < harmonics.size(); ++i) {
    if (harmonics[i] < 1) {
      return InvalidArgument("mosaic tile: entry " + std::to_string(i) +
                             " has harmonic " + std::to_string(harmonics[i]) +
                             ", must be >= 1");
    }
  }
  return MosaicTile(height, width, std::move(harmonics));
}

StatusOr<MosaicTile> MosaicTile::ForPlan(const FrequencyPlan& plan,
                                         int height,
                                         int width) {
  if (height * width != plan.size()) {
    return InvalidArgument("mosaic tile: " + std::to_string(height) + "x" +
                           std::to_string(width) + " tile cannot hold the " +
                           std::to_string(plan.size()) +
                           " frequencies of the plan");
  }
  return Create(height, width, plan.harmonics());
}

Status MosaicTile::Validate(const FrequencyPlan& plan) const {
  for (int i = 0; i < subpixel_count(); ++i) {
    if (plan.IndexOf(harmonics_[i]) < 0) {
      return InvalidArgument(
          "mosaic tile: subpixel (" + std::to_string(i / width_) + ", " +
          std::to_string(i % width_) + ") demodulates harmonic " +
          std::to_string(harmonics_[i]) +
          ", which is not in the frequency plan");
    }
  }
  for (int h : plan.harmonics()) {
    if (std::find(harmonics_.begin(), harmonics_.end(), h) ==
        harmonics_.end()) {
      return InvalidArgument("mosaic tile: no subpixel demodulates harmonic " +
                             std::to_string(h) +
                             " of the frequency plan (tile does not cover "
                             "all frequencies)");
    }
  }
  return Status::Ok();
}

}  // namespace tof
