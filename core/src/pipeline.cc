#include "tof/pipeline.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "tof/fast_polish.h"

namespace tof {
namespace {

using Clock = std::chrono::steady_clock;

// Blocks of up to kBlock macro-pixels: every block ends with partly filled
// batches in the estimator's extra passes (pixels with fewer paths,
// unconverged ones) and in polishing's, so the larger the fewer; 1024 x 16
// coefficients (256 KiB, twice) still sit in L2. A share of the pool gets
// whole blocks of at least kMinShare.
constexpr int kBlock = 1024;
constexpr int kMinShare = 256;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::int64_t NanosecondsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(b - a).count();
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

EstimatorOptions EstimatorOptionsOf(const PipelineConfig& config) {
  EstimatorOptions o;
  o.idft = config.idft;
  o.matrix_pencil = config.matrix_pencil;
  o.batch_kernels = config.batch_kernels;
  return o;
}

RefinementSettings RefinementSettingsOf(const PipelineConfig& config) {
  return {config.refinements, config.cadzow_iterations, config.polish};
}

}  // namespace

Status Pipeline::Check(const PipelineConfig& config) {
  StatusOr<int> supported =
      MaxSupportedPaths(config.method, config.plan, EstimatorOptionsOf(config));
  if (!supported.ok()) {
    return InvalidArgument(
        "method: " + std::string(MethodName(config.method)) +
        " cannot run on this frequency plan: " + supported.status().message());
  }
  const int limit = std::min(*supported, kMaxPaths);
  if (config.max_paths < 1 || config.max_paths > limit) {
    return InvalidArgument("max_paths: " + std::to_string(config.max_paths) +
                           " is not in [1, " + std::to_string(limit) +
                           "] for " + std::string(MethodName(config.method)) +
                           " with " + std::to_string(config.plan.size()) +
                           " frequencies");
  }
  return RefinementChain::Check(
      config.plan, RefinementSettingsOf(config), config.max_paths);
}

StatusOr<std::unique_ptr<Pipeline>> Pipeline::Create(
    PipelineConfig config, std::shared_ptr<const CalibrationData> calibration) {
  TOF_RETURN_IF_ERROR(Check(config));
  StatusOr<FrameDecoder> decoder =
      FrameDecoder::Create(config.tile, config.plan);
  if (!decoder.ok()) return decoder.status();
  StatusOr<MethodEstimator> estimator =
      MakeEstimator(config.method, config.plan, EstimatorOptionsOf(config));
  if (!estimator.ok()) return estimator.status();
  StatusOr<RefinementChain> chain =
      RefinementChain::Create(config.plan,
                              RefinementSettingsOf(config),
                              config.max_paths,
                              std::move(calibration));
  if (!chain.ok()) return chain.status();
  return std::unique_ptr<Pipeline>(new Pipeline(std::move(config),
                                                std::move(*decoder),
                                                std::move(*estimator),
                                                std::move(*chain)));
}

Pipeline::Pipeline(PipelineConfig config,
                   FrameDecoder decoder,
                   MethodEstimator estimator,
                   RefinementChain chain)
    : config_(std::move(config)),
      decoder_(std::move(decoder)),
      estimator_(std::move(estimator)),
      chain_(std::move(chain)) {}

template <typename Sink>
Status Pipeline::RunCubeBlocks(const PhasorCube& cube,
                               WorkerPool* pool,
                               const Sink& sink,
                               StageTimings* timings,
                               const Cancellation* cancellation) const {
  if (cube.frequency_count() != config_.plan.size()) {
    return InvalidArgument(
        "phasor cube has " + std::to_string(cube.frequency_count()) +
        " frequencies, plan has " + std::to_string(config_.plan.size()));
  }
  return RunBlocks(
      cube.pixel_count(),
      [&](int first, Eigen::Ref<PhasorMatrix> block) {
        block = cube.data.middleCols(first, block.cols());
        return Status::Ok();
      },
      pool,
      sink,
      timings,
      cancellation);
}

template <typename Sink>
Status Pipeline::RunBlocks(int pixels,
                           const BlockSource& source,
                           WorkerPool* pool,
                           const Sink& sink,
                           StageTimings* timings,
                           const Cancellation* cancellation) const {
  const auto start = Clock::now();
  std::atomic<std::int64_t> decode_ns{0};
  std::atomic<std::int64_t> refine_ns{0};
  std::atomic<std::int64_t> estimate_ns{0};
  std::atomic<std::int64_t> polish_ns{0};
  const int n = config_.plan.size();
  const int max_paths = config_.max_paths;
  const Estimator& estimator = *estimator_.estimator;
  const FastMatrixPencilEstimator* batch = estimator_.batch;
  // The batch kernel applies a chain of linear refinements itself, in
  // registers, and hands back the product for polishing.
  const PhasorMatrix& folded = chain_.folded();
  const bool fold_in_kernel = batch != nullptr && folded.size() > 0;
  const bool polish = chain_.polish();
  TOF_RETURN_IF_ERROR(ForEachPixelBlock(
      pixels, pool, kMinShare, [&](int begin, int end) -> Status {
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
          if (!fold_in_kernel) {
            TOF_RETURN_IF_ERROR(chain_.Apply(block, &product, cancellation));
          }
          const auto t2 = Clock::now();
          const std::span<PixelPaths> results(paths.data(), count);
          if (fold_in_kernel) {
            TOF_RETURN_IF_ERROR(batch->EstimateBatchTransformed(
                folded,
                block,
                max_paths,
                results,
                polish ? product.data() : nullptr));
          } else if (batch != nullptr) {
            TOF_RETURN_IF_ERROR(
                batch->EstimateBatch(block, max_paths, results));
          } else {
            for (int i = 0; i < count; ++i) {
              TOF_RETURN_IF_ERROR(CheckCancelled(cancellation));
              TOF_RETURN_IF_ERROR(
                  estimator.Estimate(block.col(i), max_paths, &paths[i]));
            }
          }
          const auto t3 = Clock::now();
          if (polish) {
            // The coefficients the estimates were solved for.
            auto solved = fold_in_kernel ? product.leftCols(count) : block;
            if (batch != nullptr) {
              TOF_RETURN_IF_ERROR(PolishBatch(
                  config_.plan, solved, chain_.polish_options(), results));
            } else {
              for (int i = 0; i < count; ++i) {
                TOF_RETURN_IF_ERROR(PolishPaths(config_.plan,
                                                solved.col(i),
                                                chain_.polish_options(),
                                                &paths[i]));
              }
            }
          }
          const auto t4 = Clock::now();
          for (int i = 0; i < count; ++i) sink(b + i, paths[i]);
          decode_ns += NanosecondsBetween(t0, t1);
          refine_ns += NanosecondsBetween(t1, t2);
          estimate_ns += NanosecondsBetween(t2, t4);
          polish_ns += NanosecondsBetween(t3, t4);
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
    timings->polish_s = scale * static_cast<double>(polish_ns);
  }
  return Status::Ok();
}

Status Pipeline::Run(const RawFrameView& frame,
                     WorkerPool* pool,
                     DepthMaps* out,
                     StageTimings* timings,
                     const Cancellation* cancellation) const {
  // Decoded block by block, on every core, into the estimator's input.
  TOF_RETURN_IF_ERROR(decoder_.CheckFrame(frame));
  const int rows = frame.rows / decoder_.tile_height();
  const int cols = frame.cols / decoder_.tile_width();
  DepthMaps maps;
  maps.Resize(rows, cols, config_.max_paths);
  TOF_RETURN_IF_ERROR(RunBlocks(
      rows * cols,
      [&](int first, Eigen::Ref<PhasorMatrix> block) {
        return decoder_.DecodeRange(frame, first, block);
      },
      pool,
      [&](int i, const PixelPaths& paths) { StorePaths(i, paths, &maps); },
      timings,
      cancellation));
  *out = std::move(maps);
  return Status::Ok();
}

Status Pipeline::RunOnCube(const PhasorCube& cube,
                           WorkerPool* pool,
                           DepthMaps* out,
                           StageTimings* timings,
                           const Cancellation* cancellation) const {
  DepthMaps maps;
  maps.Resize(cube.rows, cube.cols, config_.max_paths);
  TOF_RETURN_IF_ERROR(RunCubeBlocks(
      cube,
      pool,
      [&](int i, const PixelPaths& paths) { StorePaths(i, paths, &maps); },
      timings,
      cancellation));
  *out = std::move(maps);
  return Status::Ok();
}

Status Pipeline::RunOnCube(const PhasorCube& cube,
                           WorkerPool* pool,
                           std::vector<PixelPaths>* out,
                           StageTimings* timings,
                           const Cancellation* cancellation) const {
  std::vector<PixelPaths> paths(static_cast<std::size_t>(cube.pixel_count()));
  TOF_RETURN_IF_ERROR(RunCubeBlocks(
      cube,
      pool,
      [&](int i, const PixelPaths& p) {
        paths[static_cast<std::size_t>(i)] = p;
      },
      timings,
      cancellation));
  *out = std::move(paths);
  return Status::Ok();
}

}  // namespace tof
