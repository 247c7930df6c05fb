#include "tof/fast_polish.h"

#include <cmath>
#include <cstdlib>
#include <numeric>
#include <string>

#include "fast_polish_kernel.h"
#include "kernel_isa.h"
#include "tof/units.h"

namespace tof {
namespace {

using internal::FastPolishBatch;
using internal::FastPolishKernel;
using internal::FastPolishShape;
using internal::kFastPolishLanes;

constexpr int kMaxGrid =
    kPolishRestartGridPerFrequency * internal::kFastPolishMaxCoefficients;

FastPolishKernel SelectKernel(const char** isa_name) {
  const internal::KernelIsa isa = internal::SelectKernelIsa();
  *isa_name = internal::KernelIsaName(isa);
  switch (isa) {
    case internal::KernelIsa::kAvx512:
      return &internal::FastPolishKernelAvx512;
    case internal::KernelIsa::kAvx2:
      return &internal::FastPolishKernelAvx2;
    case internal::KernelIsa::kGeneric:
      break;
  }
  return &internal::FastPolishKernelGeneric;
}

Status PixelError(std::size_t pixel, const Status& s) {
  return Status(s.code(),
                "pixel " + std::to_string(pixel) + ": " + s.message());
}

// True when PolishPaths would accept the pixel (mirrors its checks; a pixel
// failing them is re-checked by PolishPaths itself for the exact error).
bool QuickCheck(const Complex* column,
                int n,
                const PixelPaths& paths,
                int params_per_path) {
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    sum += std::abs(column[i].real()) + std::abs(column[i].imag());
  }
  if (!std::isfinite(sum)) return false;
  const int p = paths.count;
  if (p == 0) return true;
  if (p < 0 || p > kMaxPaths || params_per_path * p > 2 * n) return false;
  for (int q = 0; q < p; ++q) {
    if (!std::isfinite(paths.depth_m[q])) return false;
  }
  return true;
}

// Pixels gathered by path count into full kernel batches: first for the
// descent (FastPolishStage::kDescend), then, for the pixels whose restart
// gate opened, for the restart rounds (kRestarts) in batches of their own.
class Batcher {
 public:
  Batcher(const FrequencyPlan& plan,
          const Eigen::Ref<const PhasorMatrix>& x,
          const PolishOptions& options,
          std::span<PixelPaths> inout,
          FastPolishKernel kernel,
          const FastPolishShape& shape)
      : plan_(plan),
        x_(x),
        options_(options),
        inout_(inout),
        kernel_(kernel),
        shape_(shape) {}

  // Queues a pixel with 1..kFastPolishMaxPaths paths from its start.
  Status Add(int pixel) {
    const int paths = inout_[pixel].count;
    Queue& q = descend_[paths - 1];
    const int lane = Enqueue(pixel, &q);
    for (int k = 0; k < paths; ++k) {
      q.batch.depth[k][lane] = inout_[pixel].depth_m[k];
    }
    return q.size == kFastPolishLanes
               ? Run(internal::FastPolishStage::kDescend, paths, &q)
               : Status::Ok();
  }

  Status Drain() {
    for (int p = 1; p <= internal::kFastPolishMaxPaths; ++p) {
      if (descend_[p - 1].size > 0) {
        TOF_RETURN_IF_ERROR(
            Run(internal::FastPolishStage::kDescend, p, &descend_[p - 1]));
      }
    }
    for (int p = 1; p <= internal::kFastPolishMaxPaths; ++p) {
      if (restart_[p - 1].size > 0) {
        TOF_RETURN_IF_ERROR(
            Run(internal::FastPolishStage::kRestarts, p, &restart_[p - 1]));
      }
    }
    return Status::Ok();
  }

 private:
  struct Queue {
    int size = 0;
    int pixel[kFastPolishLanes];
    // Lanes are written before the kernel reads them (a kDescend call
    // writes the pending state, a kRestarts call reads it).
    FastPolishBatch batch;
  };

  // Puts the pixel's coefficients in the queue's next lane; returns it.
  int Enqueue(int pixel, Queue* q) {
    const int lane = q->size;
    const Complex* column = x_.col(pixel).data();
    for (int i = 0; i < shape_.coefficients; ++i) {
      q->batch.x_re[i][lane] = column[i].real();
      q->batch.x_im[i][lane] = column[i].imag();
    }
    q->pixel[q->size++] = pixel;
    return lane;
  }

  // Moves a kDescend lane's pending state into the restart queue.
  Status Defer(const FastPolishBatch& from,
               int from_lane,
               int paths,
               int pixel) {
    Queue& q = restart_[paths - 1];
    const int lane = Enqueue(pixel, &q);
    for (int k = 0; k < paths; ++k) {
      q.batch.depth[k][lane] = from.depth[k][from_lane];
    }
    q.batch.start_cost[lane] = from.start_cost[from_lane];
    q.batch.peak_depth[lane] = from.peak_depth[from_lane];
    return q.size == kFastPolishLanes
               ? Run(internal::FastPolishStage::kRestarts, paths, &q)
               : Status::Ok();
  }

  Status Run(internal::FastPolishStage stage, int paths, Queue* q) {
    const int used = q->size;
    const int n = shape_.coefficients;
    // Unused lanes repeat the last pixel (their results are ignored).
    for (int lane = used; lane < kFastPolishLanes; ++lane) {
      for (int i = 0; i < n; ++i) {
        q->batch.x_re[i][lane] = q->batch.x_re[i][used - 1];
        q->batch.x_im[i][lane] = q->batch.x_im[i][used - 1];
      }
      for (int k = 0; k < paths; ++k) {
        q->batch.depth[k][lane] = q->batch.depth[k][used - 1];
      }
      if (stage == internal::FastPolishStage::kRestarts) {
        q->batch.start_cost[lane] = q->batch.start_cost[used - 1];
        q->batch.peak_depth[lane] = q->batch.peak_depth[used - 1];
      }
    }
    FastPolishShape shape = shape_;
    shape.paths = paths;
    shape.stage = stage;
    kernel_(shape, &q->batch);
    // The queue is free again before Defer can fill (and run) another.
    q->size = 0;
    const double range = shape.range_m;
    for (int lane = 0; lane < used; ++lane) {
      const int pixel = q->pixel[lane];
      PixelPaths* out = &inout_[pixel];
      const double outcome = q->batch.outcome[lane];
      if (outcome < 0) {
        Status s = PolishPaths(plan_, x_.col(pixel), options_, out);
        if (!s.ok()) return PixelError(pixel, s);
      } else if (outcome > 1) {
        TOF_RETURN_IF_ERROR(Defer(q->batch, lane, paths, pixel));
      } else if (outcome > 0) {
        for (int k = 0; k < paths; ++k) {
          out->depth_m[k] = WrapDepth(q->batch.depth[k][lane], range);
          out->amplitude[k] = q->batch.amplitude[k][lane];
        }
        out->residual = q->batch.residual[lane];
        SortPathsByDepth(out);
      }
    }
    return Status::Ok();
  }

  const FrequencyPlan& plan_;
  const Eigen::Ref<const PhasorMatrix>& x_;
  const PolishOptions& options_;
  std::span<PixelPaths> inout_;
  FastPolishKernel kernel_;
  FastPolishShape shape_;
  Queue descend_[internal::kFastPolishMaxPaths];
  Queue restart_[internal::kFastPolishMaxPaths];
};

// The restart periodogram's twiddles exp(+j 2 pi u / G), per thread, for the
// last grid size used.
struct Twiddles {
  int grid = 0;
  double re[kMaxGrid];
  double im[kMaxGrid];
};

const Twiddles& TwiddlesFor(int grid) {
  thread_local Twiddles table;
  if (table.grid != grid) {
    for (int u = 0; u < grid; ++u) {
      const double angle = kTwoPi * u / grid;
      table.re[u] = std::cos(angle);
      table.im[u] = std::sin(angle);
    }
    table.grid = grid;
  }
  return table;
}

}  // namespace

std::string_view PolishBatchKernelIsa() {
  const char* isa = "generic";
  SelectKernel(&isa);
  return isa;
}

Status PolishBatch(const FrequencyPlan& plan,
                   const Eigen::Ref<const PhasorMatrix>& x,
                   const PolishOptions& options,
                   std::span<PixelPaths> inout) {
  TOF_RETURN_IF_ERROR(ValidatePolishOptions(options));
  const int n = plan.size();
  if (x.rows() != n) {
    return InvalidArgument("polish: x has " + std::to_string(x.rows()) +
                           " coefficients (rows) per pixel but the plan has " +
                           std::to_string(n) + " frequencies");
  }
  if (static_cast<std::size_t>(x.cols()) != inout.size()) {
    return InvalidArgument("polish: " + std::to_string(x.cols()) +
                           " pixels but " + std::to_string(inout.size()) +
                           " path sets");
  }
  const bool complex = options.amplitude_model == AmplitudeModel::kComplex;
  const int params_per_path = complex ? 3 : 2;
  for (std::size_t i = 0; i < inout.size(); ++i) {
    if (QuickCheck(x.col(i).data(), n, inout[i], params_per_path)) continue;
    PixelPaths copy = inout[i];
    Status s = PolishPaths(plan, x.col(i), options, &copy);
    if (!s.ok()) return PixelError(i, s);
  }

  const int step = plan.HarmonicStep();
  const bool in_scope =
      !complex && step > 0 && n <= internal::kFastPolishMaxCoefficients;
  if (!in_scope) {
    for (std::size_t i = 0; i < inout.size(); ++i) {
      Status s = PolishPaths(plan, x.col(i), options, &inout[i]);
      if (!s.ok()) return PixelError(i, s);
    }
    return Status::Ok();
  }

  FastPolishShape shape;
  shape.coefficients = n;
  shape.first_harmonic = plan.harmonic(0);
  shape.harmonic_step = step;
  shape.base_wavenumber =
      2.0 * kTwoPi * plan.base_frequency_hz() / kSpeedOfLightMps;
  shape.range_m = plan.unambiguous_range_m();
  shape.max_iterations = options.max_iterations;
  shape.depth_tolerance_m = options.depth_tolerance_m;
  shape.depth_tolerance_sigma = options.depth_tolerance_sigma;
  static_assert(internal::kFastPolishRestartProbes == kPolishRestartProbes);
  for (int i = 0; i < kPolishRestartProbes; ++i) {
    shape.restart_probe_steps[i] = kPolishRestartProbeSteps[i];
    shape.restart_abandon_ratio[i] = kPolishRestartAbandonRatio[i];
  }
  shape.initial_damping = options.initial_damping;
  shape.residual_restarts = options.residual_restarts;
  shape.restart_significance = options.restart_coherence * n;
  // The grid's phase w_{l_i} t_g = 2 pi (l0 + i h) g / (G gcd) splits into a
  // common factor of modulus one and 2 pi i m g / G with m = h / gcd
  // (range = c / (2 gcd f0)); for N = 1 only the common factor remains.
  int gcd = 0;
  for (int l : plan.harmonics()) gcd = std::gcd(gcd, l);
  shape.grid = kPolishRestartGridPerFrequency * n;
  shape.grid_stride = n > 1 ? step / gcd : 0;
  const Twiddles& twiddles = TwiddlesFor(shape.grid);
  shape.twiddle_re = twiddles.re;
  shape.twiddle_im = twiddles.im;

  const char* isa = "generic";
  const FastPolishKernel kernel = SelectKernel(&isa);
  Batcher batcher(plan, x, options, inout, kernel, shape);
  for (std::size_t i = 0; i < inout.size(); ++i) {
    const int p = inout[i].count;
    if (p == 0) continue;
    if (p > internal::kFastPolishMaxPaths) {
      Status s = PolishPaths(plan, x.col(i), options, &inout[i]);
      if (!s.ok()) return PixelError(i, s);
      continue;
    }
    TOF_RETURN_IF_ERROR(batcher.Add(static_cast<int>(i)));
  }
  return batcher.Drain();
}

}  // namespace tof
