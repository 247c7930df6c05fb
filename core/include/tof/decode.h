#pragma once
// Four-bucket decode of a raw frame into a phasor cube (paper eq. 12).

#include "tof/frequency_plan.h"
#include "tof/mosaic_tile.h"
#include "tof/phasor_cube.h"
#include "tof/raw_frame.h"
#include "tof/status.h"

namespace tof {

// Decodes `frame` with the repeating `tile` into one X_l vector per
// macro-pixel, ordered as `plan`. Subpixels of a tile that demodulate the same
// harmonic are averaged. Errors (INVALID_ARGUMENT) when: rows/cols are not
// positive multiples of the tile size, the sample count is not
// rows * cols * SamplesPerSubpixel(layout), the tile does not cover the plan,
// or a sample is NaN/Inf (the message gives its subpixel row and column).
StatusOr<PhasorCube> Decode(const RawFrameView& frame,
                            const MosaicTile& tile,
                            const FrequencyPlan& plan);

}  // namespace tof
