#pragma once
// The frame pipeline: decode -> refinements (in the configured order) ->
// estimator, over every macro-pixel of a frame, on a worker pool.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "tof/calibration.h"
#include "tof/cadzow.h"
#include "tof/cancellation.h"
#include "tof/decode.h"
#include "tof/depth_maps.h"
#include "tof/estimator.h"
#include "tof/idft_estimator.h"
#include "tof/matrix_pencil.h"
#include "tof/mosaic_tile.h"
#include "tof/path_polish.h"
#include "tof/raw_frame.h"
#include "tof/status.h"
#include "tof/worker_pool.h"

namespace tof {

enum class Refinement {
  kIrf,                    // divide by the calibration's IRF gains
  kSelfCompensation,       // multiply by the calibration's C (eq. 19)
  kPdfSelfCompensation,    // multiply by the calibration's PDF C (eq. 21)
  kCadzow,                 // Algorithm 1, rank = max_paths
  // After estimation: nonlinear least-squares polishing of the estimated
  // paths against the refined coefficients (path_polish.h, real amplitudes:
  // use it on IRF-calibrated or self-compensated data). Must be last.
  kPolish,
};
// "irf", "sc", "pdf-sc", "cadzow", "polish"
std::string_view RefinementName(Refinement r);
StatusOr<Refinement> ParseRefinement(std::string_view name);
// True for the refinements that read calibration data (IRF, SC, PDF-SC).
bool RefinementNeedsCalibration(Refinement r);

struct PipelineConfig {
  FrequencyPlan plan = FrequencyPlan::Default();
  MosaicTile tile = MosaicTile::Default();
  Method method = Method::kMatrixPencil;
  int max_paths = 1;
  std::vector<Refinement> refinements;  // applied in this order
  IdftOptions idft;
  MatrixPencilOptions matrix_pencil;
  int cadzow_iterations = 15;
  PolishOptions polish;  // used when refinements end with kPolish
};

// Wall time spent per stage for one frame, seconds.
struct StageTimings {
  double decode_s = 0;
  double refine_s = 0;
  double estimate_s = 0;
};

class Pipeline final {
 public:
  // Validates the configuration against the calibration: the tile covers the
  // plan, max_paths within what the method supports, every refinement has
  // the calibration data it needs (FAILED_PRECONDITION naming it), the
  // calibration's plan equals the config's. `calibration` may be null when no
  // refinement needs it.
  static StatusOr<std::unique_ptr<Pipeline>> Create(
      PipelineConfig config,
      std::shared_ptr<const CalibrationData> calibration);

  const PipelineConfig& config() const { return config_; }
  const CalibrationData* calibration() const { return calibration_.get(); }

  // Runs the whole pipeline on one raw frame. `pool` may be null (runs on the
  // calling thread). Errors name what is wrong with the frame; `out` is
  // untouched on error. When `cancellation` (may be null) is cancelled
  // while the frame runs, returns CANCELLED within about one block of
  // macro-pixels (tof/cancellation.h), `out` untouched.
  Status Run(const RawFrameView& frame,
             WorkerPool* pool,
             DepthMaps* out,
             StageTimings* timings = nullptr,
             const Cancellation* cancellation = nullptr) const;
  // Same from an already decoded cube (refinements + estimation).
  Status RunOnCube(PhasorCube cube,
                   WorkerPool* pool,
                   DepthMaps* out,
                   StageTimings* timings = nullptr,
                   const Cancellation* cancellation = nullptr) const;

 private:
  // Fills `block` (N x block.cols()) with macro-pixels first, first + 1, ...
  using BlockSource =
      std::function<Status(int first, Eigen::Ref<PhasorMatrix> block)>;

  Pipeline(PipelineConfig config,
           std::shared_ptr<const CalibrationData> calibration,
           std::unique_ptr<Estimator> estimator,
           FrameDecoder decoder);
  // With the batch estimator: loading (decode), refinements and estimation
  // fused block by block on the pool, for a rows x cols macro-pixel frame.
  Status RunFused(int rows,
                  int cols,
                  const BlockSource& source,
                  WorkerPool* pool,
                  DepthMaps* out,
                  StageTimings* timings,
                  const Cancellation* cancellation) const;

  PipelineConfig config_;
  FrameDecoder decoder_;
  std::shared_ptr<const CalibrationData> calibration_;
  std::unique_ptr<Estimator> estimator_;
  // The linear refinements (IRF, SC, PDF-SC) as one N x N matrix, applied
  // by the batch kernel; empty when there is nothing to fold.
  PhasorMatrix folded_linear_chain_;
};

}  // namespace tof
