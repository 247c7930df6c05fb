#include "tof/decode.h"

#include <cmath>
#include <string>
#include <vector>

namespace tof {

StatusOr<PhasorCube> Decode(const RawFrameView& frame,
                            const MosaicTile& tile,
                            const FrequencyPlan& plan) {
  TOF_RETURN_IF_ERROR(tile.Validate(plan));
  if (frame.rows <= 0 || frame.cols <= 0 || frame.rows % tile.height() != 0 ||
      frame.cols % tile.width() != 0) {
    return InvalidArgument(
        "frame: " + std::to_string(frame.rows) + "x" +
        std::to_string(frame.cols) +
        " subpixels is not a positive multiple of the " +
        std::to_string(tile.height()) + "x" + std::to_string(tile.width()) +
        " mosaic tile");
  }
  const int spp = SamplesPerSubpixel(frame.layout);
  const std::size_t expected =
      static_cast<std::size_t>(frame.rows) * frame.cols * spp;
  if (frame.samples.size() != expected) {
    return InvalidArgument("frame: expected " + std::to_string(expected) +
                           " samples (" + std::to_string(frame.rows) + " x " +
                           std::to_string(frame.cols) + " x " +
                           std::to_string(spp) + "), got " +
                           std::to_string(frame.samples.size()));
  }

  // Tile entry -> plan index, and 1 / (number of subpixels per harmonic).
  const int n = plan.size();
  std::vector<int> index_of_entry(tile.subpixel_count());
  std::vector<int> multiplicity(n, 0);
  for (int i = 0; i < tile.subpixel_count(); ++i) {
    index_of_entry[i] = plan.IndexOf(tile.harmonics()[i]);
    ++multiplicity[index_of_entry[i]];
  }
  std::vector<double> weight(n);
  for (int k = 0; k < n; ++k) weight[k] = 1.0 / multiplicity[k];

  PhasorCube cube;
  cube.rows = frame.rows / tile.height();
  cube.cols = frame.cols / tile.width();
  cube.data = PhasorMatrix::Zero(n, cube.pixel_count());
  const float* s = frame.samples.data();
  for (int r = 0; r < frame.rows; ++r) {
    const int mr = r / tile.height();
    const int tr = r % tile.height();
    for (int c = 0; c < frame.cols; ++c) {
      const float* v = s + (static_cast<std::size_t>(r) * frame.cols + c) * spp;
      double re, im;
      if (frame.layout == SampleLayout::kFourTap) {
        // X = (m(0) - m(pi)) + j (m(3pi/2) - m(pi/2))
        re = static_cast<double>(v[0]) - v[1];
        im = static_cast<double>(v[3]) - v[2];
      } else {
        // d1 = m(0) - m(pi), d2 = m(pi/2) - m(3pi/2)  ->  X = d1 - j d2
        re = v[0];
        im = -static_cast<double>(v[1]);
      }
      if (!std::isfinite(re) || !std::isfinite(im)) {
        return InvalidArgument("frame: non-finite sample (NaN or Inf) at "
                               "subpixel row " +
                               std::to_string(r) + ", column " +
                               std::to_string(c));
      }
      const int k = index_of_entry[tr * tile.width() + c % tile.width()];
      cube.data(k, mr * cube.cols + c / tile.width()) +=
          Complex(re, im) * weight[k];
    }
  }
  return cube;
}

}  // namespace tof
