#include "tof/pipeline.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <vector>

#include "tof/baseline_estimator.h"
#include "tof/cadzow.h"
#include "tof/decode.h"
#include "tof/fast_matrix_pencil.h"
#include "tof/fast_polish.h"
#include "tof/irf_calibration.h"
#include "tof/self_compensation.h"

namespace tof {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Runs body(pixel) over every pixel, on the pool when there is one. Returns
// the first error any pixel reported.
Status ForEachPixel(int pixels,
                    WorkerPool* pool,
                    const std::function<Status(int)>& body) {
  std::mutex mutex;
  Status first_error;
  auto run = [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      Status s = body(static_cast<int>(i));
      if (!s.ok()) {
        std::lock_guard<std::mutex> lock(mutex);
        if (first_error.ok()) first_error = std::move(s);
        return;
      }
    }
  };
  if (pool == nullptr) {
    run(0, static_cast<std::size_t>(pixels));
  } else {
    const std::size_t grain = std::max<std::size_t>(
        16, static_cast<std::size_t>(pixels) / (8 * std::max(1u, pool->size())));
    pool->ParallelFor(static_cast<std::size_t>(pixels), grain, run);
  }
  return first_error;
}

// Runs body(begin, end) over [0, pixels) in blocks, on the pool when there
// is one. Returns the first error a block reported.
Status ForEachPixelBlock(int pixels,
                         WorkerPool* pool,
                         int min_block,
                         const std::function<Status(int, int)>& body) {
  std::mutex mutex;
  Status first_error;
  auto run = [&](std::size_t begin, std::size_t end) {
    Status s = body(static_cast<int>(begin), static_cast<int>(end));
    if (!s.ok()) {
      std::lock_guard<std::mutex> lock(mutex);
      if (first_error.ok()) first_error = std::move(s);
    }
  };
  if (pool == nullptr) {
    run(0, static_cast<std::size_t>(pixels));
  } else {
    const std::size_t grain = std::max<std::size_t>(
        min_block,
        static_cast<std::size_t>(pixels) / (8 * std::max(1u, pool->size())));
    pool->ParallelFor(static_cast<std::size_t>(pixels), grain, run);
  }
  return first_error;
}

// Writes pixel i's paths into the maps (float32; unused paths stay NaN).
void StorePaths(int i, const PixelPaths& paths, DepthMaps* maps) {
  const std::size_t plane = maps->plane_size();
  for (int k = 0; k < paths.count; ++k) {
    maps->depth_m[k * plane + i] = static_cast<float>(paths.depth_m[k]);
    maps->amplitude[k * plane + i] = static_cast<float>(paths.amplitude[k]);
  }
  maps->path_count[i] = static_cast<std::uint8_t>(paths.count);
  maps->residual[i] = static_cast<float>(paths.residual);
}

std::int64_t NanosecondsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(b - a).count();
}

// Polishing, when configured, is the last refinement (Pipeline::Create).
bool EndsWithPolish(const std::vector<Refinement>& refinements) {
  return !refinements.empty() && refinements.back() == Refinement::kPolish;
}

// True when every refinement that changes the coefficients is linear in
// them (IRF, SC, PDF-SC: all but Cadzow; a trailing polish refits the
// estimates and leaves the coefficients alone).
bool LinearRefinementsOnly(const std::vector<Refinement>& refinements) {
  for (Refinement r : refinements) {
    if (r == Refinement::kCadzow) return false;
  }
  return true;
}

// CANCELLED once `c` is cancelled, else OK.
Status CheckCancelled(const Cancellation* c) {
  return IsCancelled(c) ? Cancelled("frame: cancelled while it ran")
                        : Status::Ok();
}

}  // namespace

std::string_view RefinementName(Refinement r) {
  switch (r) {
    case Refinement::kIrf:
      return "irf";
    case Refinement::kSelfCompensation:
      return "sc";
    case Refinement::kPdfSelfCompensation:
      return "pdf-sc";
    case Refinement::kCadzow:
      return "cadzow";
    case Refinement::kPolish:
      return "polish";
  }
  return "unknown";
}

StatusOr<Refinement> ParseRefinement(std::string_view name) {
  for (Refinement r : {Refinement::kIrf, Refinement::kSelfCompensation,
                       Refinement::kPdfSelfCompensation, Refinement::kCadzow,
                       Refinement::kPolish}) {
    if (name == RefinementName(r)) return r;
  }
  return InvalidArgument("unknown refinement '" + std::string(name) +
                         "' (expected irf, sc, pdf-sc, cadzow or polish)");
}

bool RefinementNeedsCalibration(Refinement r) {
  return r == Refinement::kIrf || r == Refinement::kSelfCompensation ||
         r == Refinement::kPdfSelfCompensation;
}

Pipeline::Pipeline(PipelineConfig config,
                   std::shared_ptr<const CalibrationData> calibration,
                   std::unique_ptr<Estimator> estimator,
                   FrameDecoder decoder)
    : config_(std::move(config)),
      decoder_(std::move(decoder)),
      calibration_(std::move(calibration)),
      estimator_(std::move(estimator)) {
  // A chain of linear refinements (IRF, SC, PDF-SC) is one N x N matrix,
  // which the batch kernel applies in registers; polishing, which can only
  // come last, then works on the product the kernel hands back. Built once
  // here when there is something to fold: a linear refinement besides a
  // trailing polish.
  const bool polish = EndsWithPolish(config_.refinements);
  if (!LinearRefinementsOnly(config_.refinements) ||
      config_.refinements.size() <= (polish ? 1u : 0u)) {
    return;
  }
  const int n = config_.plan.size();
  folded_linear_chain_ = PhasorMatrix::Identity(n, n);
  for (Refinement r : config_.refinements) {
    if (r == Refinement::kIrf) {
      folded_linear_chain_.array().colwise() /= calibration_->irf_gains.array();
    } else if (r == Refinement::kSelfCompensation) {
      folded_linear_chain_ = calibration_->compensation * folded_linear_chain_;
    } else if (r == Refinement::kPdfSelfCompensation) {
      folded_linear_chain_ =
          calibration_->pdf_compensation * folded_linear_chain_;
    }
  }
}

StatusOr<std::unique_ptr<Pipeline>> Pipeline::Create(
    PipelineConfig config,
    std::shared_ptr<const CalibrationData> calibration) {
  StatusOr<FrameDecoder> decoder = FrameDecoder::Create(config.tile, config.plan);
  if (!decoder.ok()) return decoder.status();

  StatusOr<std::unique_ptr<Estimator>> estimator =
      InvalidArgument("pipeline: unknown method");
  switch (config.method) {
    case Method::kBaseline:
      estimator = MakeBaselineEstimator(config.plan);
      break;
    case Method::kIdft:
      estimator = MakeIdftEstimator(config.plan, config.idft);
      break;
    case Method::kMatrixPencil: {
      // The batch implementation of the same estimator (fast_matrix_pencil.h);
      // MakeMatrixPencilEstimator stays the reference it is tested against.
      auto fast = MakeFastMatrixPencilEstimator(config.plan, config.matrix_pencil);
      if (fast.ok()) {
        estimator = std::unique_ptr<Estimator>(std::move(*fast));
      } else {
        estimator = fast.status();
      }
      break;
    }
  }
  if (!estimator.ok()) return estimator.status();
  const int supported = (*estimator)->max_supported_paths();
  if (config.max_paths < 1 || config.max_paths > supported) {
    return InvalidArgument("max_paths: " + std::to_string(config.max_paths) +
                           " is not in [1, " + std::to_string(supported) +
                           "] for method " +
                           std::string(MethodName(config.method)) + " with " +
                           std::to_string(config.plan.size()) + " frequencies");
  }

  bool needs_calibration = false;
  for (Refinement r : config.refinements) {
    const std::string name(RefinementName(r));
    if (r == Refinement::kCadzow) {
      TOF_RETURN_IF_ERROR(ValidateCadzow(
          config.plan, {config.cadzow_iterations, config.max_paths}));
      continue;
    }
    if (r == Refinement::kPolish) {
      if (r != config.refinements.back()) {
        return InvalidArgument(
            "refinement 'polish' works on the estimated paths and must be the "
            "last refinement");
      }
      TOF_RETURN_IF_ERROR(ValidatePolishOptions(config.polish));
      continue;
    }
    needs_calibration = true;
    if (calibration == nullptr) {
      return FailedPrecondition("refinement '" + name +
                                "' needs a calibration, none was given");
    }
    const bool present =
        (r == Refinement::kIrf && calibration->irf_gains.size() > 0) ||
        (r == Refinement::kSelfCompensation &&
         calibration->compensation.size() > 0) ||
        (r == Refinement::kPdfSelfCompensation &&
         calibration->pdf_compensation.size() > 0);
    if (!present) {
      const char* field = r == Refinement::kIrf ? "irf_gains"
                          : r == Refinement::kSelfCompensation
                              ? "compensation"
                              : "pdf_compensation";
      return FailedPrecondition("refinement '" + name + "' needs the " + field +
                                " of calibration '" + calibration->id +
                                "', which has none");
    }
  }
  if (needs_calibration) {
    TOF_RETURN_IF_ERROR(ValidateCalibration(*calibration));
    if (!(calibration->plan == config.plan)) {
      return FailedPrecondition("calibration '" + calibration->id +
                                "' was made for a different frequency plan");
    }
  }
  return std::unique_ptr<Pipeline>(
      new Pipeline(std::move(config), std::move(calibration),
                   std::move(*estimator), std::move(*decoder)));
}

Status Pipeline::Run(const RawFrameView& frame,
                     WorkerPool* pool,
                     DepthMaps* out,
                     StageTimings* timings,
                     const Cancellation* cancellation) const {
  if (dynamic_cast<const FastMatrixPencilEstimator*>(estimator_.get()) !=
      nullptr) {
    // Decoded block by block, on every core, into the estimator's input.
    TOF_RETURN_IF_ERROR(decoder_.CheckFrame(frame));
    return RunFused(
        frame.rows / decoder_.tile_height(), frame.cols / decoder_.tile_width(),
        [&](int first, Eigen::Ref<PhasorMatrix> block) {
          return decoder_.DecodeRange(frame, first, block);
        },
        pool, out, timings, cancellation);
  }
  const auto start = Clock::now();
  StatusOr<PhasorCube> cube = Decode(frame, config_.tile, config_.plan);
  if (!cube.ok()) return cube.status();
  if (timings != nullptr) timings->decode_s = SecondsSince(start);
  return RunOnCube(std::move(*cube), pool, out, timings, cancellation);
}

Status Pipeline::RunOnCube(PhasorCube cube,
                           WorkerPool* pool,
                           DepthMaps* out,
                           StageTimings* timings,
                           const Cancellation* cancellation) const {
  if (cube.frequency_count() != config_.plan.size()) {
    return InvalidArgument("phasor cube has " +
                           std::to_string(cube.frequency_count()) +
                           " frequencies, plan has " +
                           std::to_string(config_.plan.size()));
  }
  if (dynamic_cast<const FastMatrixPencilEstimator*>(estimator_.get()) !=
      nullptr) {
    return RunFused(
        cube.rows, cube.cols,
        [&](int first, Eigen::Ref<PhasorMatrix> block) {
          block = cube.data.middleCols(first, block.cols());
          return Status::Ok();
        },
        pool, out, timings, cancellation);
  }
  const bool polish = EndsWithPolish(config_.refinements);
  auto start = Clock::now();
  for (Refinement r : config_.refinements) {
    switch (r) {
      case Refinement::kIrf:
        TOF_RETURN_IF_ERROR(ApplyIrfGains(calibration_->irf_gains, &cube));
        break;
      case Refinement::kSelfCompensation:
        TOF_RETURN_IF_ERROR(ApplyCompensation(calibration_->compensation, &cube));
        break;
      case Refinement::kPdfSelfCompensation:
        TOF_RETURN_IF_ERROR(
            ApplyCompensation(calibration_->pdf_compensation, &cube));
        break;
      case Refinement::kCadzow: {
        const CadzowOptions options{config_.cadzow_iterations, config_.max_paths};
        TOF_RETURN_IF_ERROR(ForEachPixel(cube.pixel_count(), pool, [&](int i) {
          TOF_RETURN_IF_ERROR(CheckCancelled(cancellation));
          CadzowDenoise(options, cube.data.col(i));
          return Status::Ok();
        }));
        break;
      }
      case Refinement::kPolish:
        break;  // after estimation, below
    }
  }
  if (timings != nullptr) timings->refine_s = SecondsSince(start);

  start = Clock::now();
  DepthMaps maps;
  maps.Resize(cube.rows, cube.cols, config_.max_paths);
  TOF_RETURN_IF_ERROR(ForEachPixel(cube.pixel_count(), pool, [&](int i) {
    TOF_RETURN_IF_ERROR(CheckCancelled(cancellation));
    PixelPaths paths;
    TOF_RETURN_IF_ERROR(
        estimator_->Estimate(cube.data.col(i), config_.max_paths, &paths));
    if (polish) {
      TOF_RETURN_IF_ERROR(
          PolishPaths(config_.plan, cube.data.col(i), config_.polish, &paths));
    }
    StorePaths(i, paths, &maps);
    return Status::Ok();
  }));
  if (timings != nullptr) timings->estimate_s = SecondsSince(start);
  *out = std::move(maps);
  return Status::Ok();
}

Status Pipeline::RunFused(int rows,
                          int cols,
                          const BlockSource& source,
                          WorkerPool* pool,
                          DepthMaps* out,
                          StageTimings* timings,
                          const Cancellation* cancellation) const {
  const auto* batch_estimator =
      static_cast<const FastMatrixPencilEstimator*>(estimator_.get());
  const bool polish = EndsWithPolish(config_.refinements);
  const auto start = Clock::now();
  DepthMaps maps;
  maps.Resize(rows, cols, config_.max_paths);
  // Stage times are the fused wall time split by the CPU time each stage
  // took.
  std::atomic<std::int64_t> decode_ns{0};
  std::atomic<std::int64_t> refine_ns{0};
  std::atomic<std::int64_t> estimate_ns{0};
  const CadzowOptions cadzow{config_.cadzow_iterations, config_.max_paths};
  const int n = config_.plan.size();
  const bool linear = LinearRefinementsOnly(config_.refinements);
  const PhasorMatrix& transform = folded_linear_chain_;
  // Blocks of up to kBlock macro-pixels: every block ends with partly
  // filled batches in the estimator's extra passes (pixels with fewer
  // paths, unconverged ones) and in polishing's, so the larger the fewer;
  // 1024 x 16 coefficients (256 KiB, twice) still sit in L2. A share of the
  // pool gets whole blocks of at least kMinShare.
  constexpr int kBlock = 1024;
  constexpr int kMinShare = 256;
  TOF_RETURN_IF_ERROR(ForEachPixelBlock(
      rows * cols, pool, kMinShare, [&](int begin, int end) -> Status {
        const int block_size = std::min(kBlock, end - begin);
        std::vector<PixelPaths> paths(static_cast<std::size_t>(block_size));
        PhasorMatrix work(n, block_size);
        PhasorMatrix product(n, block_size);
        for (int b = begin; b < end; b += block_size) {
          TOF_RETURN_IF_ERROR(CheckCancelled(cancellation));
          const int count = std::min(block_size, end - b);
          const auto t0 = Clock::now();
          auto block = work.leftCols(count);
          TOF_RETURN_IF_ERROR(source(b, block));
          const auto t1 = Clock::now();
          const std::span<PixelPaths> results(paths.data(), count);
          if (linear) {
            // The coefficients the estimates were solved for: the product
            // (written by the kernel) or the block itself.
            auto solved = transform.size() > 0 ? product.leftCols(count)
                                               : block;
            TOF_RETURN_IF_ERROR(
                transform.size() > 0
                    ? batch_estimator->EstimateBatchTransformed(
                          transform, block, config_.max_paths, results,
                          polish ? product.data() : nullptr)
                    : batch_estimator->EstimateBatch(block, config_.max_paths,
                                                     results));
            if (polish) {
              TOF_RETURN_IF_ERROR(PolishBatch(config_.plan, solved,
                                              config_.polish, results));
            }
            for (int i = 0; i < count; ++i) StorePaths(b + i, paths[i], &maps);
            const auto t2 = Clock::now();
            decode_ns += NanosecondsBetween(t0, t1);
            estimate_ns += NanosecondsBetween(t1, t2);
            continue;
          }
          for (Refinement r : config_.refinements) {
            switch (r) {
              case Refinement::kIrf:
                block.array().colwise() /= calibration_->irf_gains.array();
                break;
              case Refinement::kSelfCompensation:
                product.leftCols(count).noalias() =
                    calibration_->compensation * block;
                block = product.leftCols(count);
                break;
              case Refinement::kPdfSelfCompensation:
                product.leftCols(count).noalias() =
                    calibration_->pdf_compensation * block;
                block = product.leftCols(count);
                break;
              case Refinement::kCadzow:
                for (int i = 0; i < count; ++i) {
                  TOF_RETURN_IF_ERROR(CheckCancelled(cancellation));
                  CadzowDenoise(cadzow, block.col(i));
                }
                break;
              case Refinement::kPolish:
                break;  // after estimation, below
            }
          }
          const auto t2 = Clock::now();
          TOF_RETURN_IF_ERROR(
              batch_estimator->EstimateBatch(block, config_.max_paths, results));
          if (polish) {
            TOF_RETURN_IF_ERROR(
                PolishBatch(config_.plan, block, config_.polish, results));
          }
          for (int i = 0; i < count; ++i) StorePaths(b + i, paths[i], &maps);
          const auto t3 = Clock::now();
          decode_ns += NanosecondsBetween(t0, t1);
          refine_ns += NanosecondsBetween(t1, t2);
          estimate_ns += NanosecondsBetween(t2, t3);
        }
        return Status::Ok();
      }));
  if (timings != nullptr) {
    const double wall = SecondsSince(start);
    const double total =
        static_cast<double>(decode_ns + refine_ns + estimate_ns);
    const double scale = total > 0 ? wall / total : 0.0;
    timings->decode_s = scale * static_cast<double>(decode_ns);
    timings->refine_s = scale * static_cast<double>(refine_ns);
    timings->estimate_s = wall - timings->decode_s - timings->refine_s;
  }
  *out = std::move(maps);
  return Status::Ok();
}

}  // namespace tof
