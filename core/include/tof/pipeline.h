#pragma once
// The frame pipeline: decode -> refinements (in the configured order) ->
// estimator -> polishing, over every macro-pixel of a frame, block by block
// on a worker pool. The one place a refinement is applied: the estimator
// comes from MakeEstimator (make_estimator.h), the refinements from
// RefinementChain (refinement_chain.h), both built once in Create.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "tof/calibration.h"
#include "tof/cancellation.h"
#include "tof/decode.h"
#include "tof/depth_maps.h"
#include "tof/estimator.h"
#include "tof/idft_estimator.h"
#include "tof/make_estimator.h"
#include "tof/matrix_pencil.h"
#include "tof/mosaic_tile.h"
#include "tof/path_polish.h"
#include "tof/pixel_paths.h"
#include "tof/raw_frame.h"
#include "tof/refinement_chain.h"
#include "tof/status.h"
#include "tof/worker_pool.h"

namespace tof {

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
  // Matrix pencil: the batch kernels (the service's) or the per-pixel
  // reference (EstimatorOptions::batch_kernels).
  bool batch_kernels = true;
};

// Wall time spent per stage for one frame, seconds. Stages run
// interleaved, block by block; each gets the share of the wall time that its
// CPU time had.
struct StageTimings {
  double decode_s = 0;
  double refine_s = 0;    // the refinements on the coefficients
  double estimate_s = 0;  // the estimator, polishing included
  double polish_s = 0;    // the part of estimate_s spent polishing
};

class Pipeline final {
 public:
  // The rules that need no calibration, for whoever builds a config (the
  // wire checks a client's with it): the method runs on the plan, max_paths
  // is within what it supports (and kMaxPaths), and the refinements obey
  // RefinementChain::Check. INVALID_ARGUMENT starting with the field, named
  // as in PipelineConfig (and tof.v1.StreamConfig): "method: ...",
  // "max_paths: ...", "refinements[2]: ...", "polish: ...".
  static Status Check(const PipelineConfig& config);

  // Check, then against the calibration: the tile covers the plan, every
  // refinement has the calibration data it needs (FAILED_PRECONDITION
  // naming it), the calibration's plan equals the config's. `calibration`
  // may be null when no refinement needs it.
  static StatusOr<std::unique_ptr<Pipeline>> Create(
      PipelineConfig config,
      std::shared_ptr<const CalibrationData> calibration);

  const PipelineConfig& config() const { return config_; }
  const CalibrationData* calibration() const { return chain_.calibration(); }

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
  Status RunOnCube(const PhasorCube& cube,
                   WorkerPool* pool,
                   DepthMaps* out,
                   StageTimings* timings = nullptr,
                   const Cancellation* cancellation = nullptr) const;
  // Same, with each pixel's paths in double precision (cube column order),
  // as the accuracy harness needs them.
  Status RunOnCube(const PhasorCube& cube,
                   WorkerPool* pool,
                   std::vector<PixelPaths>* out,
                   StageTimings* timings = nullptr,
                   const Cancellation* cancellation = nullptr) const;

 private:
  // Fills `block` (N x block.cols()) with macro-pixels first, first + 1, ...
  using BlockSource =
      std::function<Status(int first, Eigen::Ref<PhasorMatrix> block)>;

  Pipeline(PipelineConfig config,
           FrameDecoder decoder,
           MethodEstimator estimator,
           RefinementChain chain);
  // Loading (decode or copy), refinements, estimation and polishing, fused
  // block by block on the pool, for `pixels` macro-pixels. sink(i, paths)
  // receives pixel i's paths, from the pool's threads, once per pixel (a
  // template, so that storing a pixel costs no indirect call).
  template <typename Sink>
  Status RunBlocks(int pixels,
                   const BlockSource& source,
                   WorkerPool* pool,
                   const Sink& sink,
                   StageTimings* timings,
                   const Cancellation* cancellation) const;
  template <typename Sink>
  Status RunCubeBlocks(const PhasorCube& cube,
                       WorkerPool* pool,
                       const Sink& sink,
                       StageTimings* timings,
                       const Cancellation* cancellation) const;

  PipelineConfig config_;
  FrameDecoder decoder_;
  MethodEstimator estimator_;
  RefinementChain chain_;
};

}  // namespace tof
