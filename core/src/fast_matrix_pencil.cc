#include "tof/fast_matrix_pencil.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>

#include "estimator_support.h"
#include "fast_matrix_pencil_kernel.h"
#include "tof/path_count.h"
#include "tof/units.h"

namespace tof {
namespace internal {

FastMpKernel SelectFastMpKernel(const char** isa_name) {
  // TOF_FAST_MP_ISA=generic|avx2|avx512 selects a variant (for measurements
  // and tests); unset: AVX-512 where the CPU has it, else generic. The AVX2
  // variant is not picked automatically: with GCC 12 its 8-lane masks lower
  // poorly and it measured slower than the generic (SSE2) one
  // (docs/performance.md).
  const char* requested = std::getenv("TOF_FAST_MP_ISA");
  const std::string want = requested != nullptr ? requested : "avx512";
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && \
    defined(TOF_FAST_MP_X86_VARIANTS)
  __builtin_cpu_init();
  if (want == "avx512" && __builtin_cpu_supports("avx512f")) {
    *isa_name = "avx512";
    return &FastMpKernelAvx512;
  }
  if (want == "avx2" && __builtin_cpu_supports("avx2") &&
      __builtin_cpu_supports("fma")) {
    *isa_name = "avx2";
    return &FastMpKernelAvx2;
  }
#endif
  *isa_name = "generic";
  return &FastMpKernelGeneric;
}

}  // namespace internal

namespace {

using internal::FastMpBatch;
using internal::FastMpShape;
using internal::kFastMpLanes;

// Same rule as the reference (matrix_pencil.cc): L = N / 2 unless given,
// clamped so that L >= P and 2 (N - L) >= P.
int ChoosePencilParameter(int requested, int n, int p) {
  const int upper = n - (p + 1) / 2;
  const int l = requested > 0 ? requested : n / 2;
  return std::clamp(l, std::min(p, upper), upper);
}

class FastMatrixPencil final : public FastMatrixPencilEstimator {
 public:
  FastMatrixPencil(FrequencyPlan plan,
                   MatrixPencilOptions options,
                   std::unique_ptr<Estimator> reference)
      : plan_(std::move(plan)),
        options_(options),
        reference_(std::move(reference)) {
    kernel_ = internal::SelectFastMpKernel(&isa_);
    step_ = plan_.size() > 1 ? plan_.HarmonicStep() : plan_.harmonic(0);
    shift_period_s_ = 1.0 / (step_ * plan_.base_frequency_hz());
    step_angular_ = kTwoPi * step_ * plan_.base_frequency_hz();
  }

  std::string_view name() const override { return reference_->name(); }
  int max_supported_paths() const override {
    return reference_->max_supported_paths();
  }
  std::string_view kernel_isa() const override { return isa_; }
  FastMatrixPencilStats stats() const override {
    FastMatrixPencilStats s;
    s.pixels = pixels_.load(std::memory_order_relaxed);
    s.reference_pixels = reference_pixels_.load(std::memory_order_relaxed);
    s.exact_eigensolver_batches = jacobi_batches_.load(std::memory_order_relaxed);
    return s;
  }

  Status Estimate(const Eigen::Ref<const PhasorVector>& x,
                  int max_paths,
                  PixelPaths* out) const override {
    TOF_RETURN_IF_ERROR(internal::CheckEstimateInput(
        name(), x, plan_.size(), max_paths, max_supported_paths()));
    pixels_.fetch_add(1, std::memory_order_relaxed);
    FastMpShape shape;
    if (!KernelShape(max_paths, &shape)) {
      reference_pixels_.fetch_add(1, std::memory_order_relaxed);
      return reference_->Estimate(x, max_paths, out);
    }
    // One pixel in every lane (a batch costs the same as one lane).
    FastMpBatch batch;
    for (int i = 0; i < shape.coefficients; ++i) {
      for (int lane = 0; lane < kFastMpLanes; ++lane) {
        batch.y_re[i][lane] = x[i].real();
        batch.y_im[i][lane] = x[i].imag();
      }
    }
    kernel_(shape, &batch);
    jacobi_batches_.fetch_add(batch.jacobi_batches, std::memory_order_relaxed);
    const int p = batch.solved[0] != 0 ? PathCount(batch, 0, max_paths) : 0;
    if (p > 0 && p < max_paths) {
      FastMpShape sub = shape;
      sub.paths = p;
      kernel_(sub, &batch);
      jacobi_batches_.fetch_add(batch.jacobi_batches, std::memory_order_relaxed);
    }
    if (batch.solved[0] == 0) {
      reference_pixels_.fetch_add(1, std::memory_order_relaxed);
      return reference_->Estimate(x, max_paths, out);
    }
    Unpack(batch, 0, p, out);
    return Status::Ok();
  }

  Status EstimateBatch(const Eigen::Ref<const PhasorMatrix>& x,
                       int max_paths,
                       std::span<PixelPaths> out) const override {
    return Batch(nullptr, x, max_paths, out);
  }

  Status EstimateBatchTransformed(const PhasorMatrix& transform,
                                  const Eigen::Ref<const PhasorMatrix>& x,
                                  int max_paths,
                                  std::span<PixelPaths> out) const override {
    const int n = plan_.size();
    if (transform.rows() != n || transform.cols() != n) {
      return InvalidArgument(std::string(name()) + ": transform is " +
                             std::to_string(transform.rows()) + " x " +
                             std::to_string(transform.cols()) + ", expected " +
                             std::to_string(n) + " x " + std::to_string(n));
    }
    if (!transform.allFinite()) {
      return InvalidArgument(std::string(name()) +
                             ": transform has a non-finite entry");
    }
    return Batch(&transform, x, max_paths, out);
  }

 private:
  Status Batch(const PhasorMatrix* transform,
               const Eigen::Ref<const PhasorMatrix>& x,
               int max_paths,
               std::span<PixelPaths> out) const {
    const int n = plan_.size();
    if (x.rows() != n) {
      return InvalidArgument(std::string(name()) + ": expected " +
                             std::to_string(n) +
                             " coefficients (rows) per pixel, got " +
                             std::to_string(x.rows()));
    }
    if (static_cast<std::size_t>(x.cols()) != out.size()) {
      return InvalidArgument(std::string(name()) + ": " +
                             std::to_string(x.cols()) + " pixels but " +
                             std::to_string(out.size()) + " outputs");
    }
    if (max_paths < 1 || max_paths > max_supported_paths()) {
      return InvalidArgument(std::string(name()) + ": max_paths " +
                             std::to_string(max_paths) + " is not in [1, " +
                             std::to_string(max_supported_paths()) + "]");
    }
    const int count = static_cast<int>(x.cols());
    pixels_.fetch_add(count, std::memory_order_relaxed);
    FastMpShape shape;
    if (!KernelShape(max_paths, &shape)) {
      reference_pixels_.fetch_add(count, std::memory_order_relaxed);
      for (int p = 0; p < count; ++p) {
        Status s = ReferenceEstimate(transform, x.col(p), max_paths, &out[p]);
        if (!s.ok()) return PixelError(p, s);
      }
      return Status::Ok();
    }
    // The transform, split into real and imaginary planes (row-major).
    double transform_re[internal::kFastMpMaxCoefficients *
                        internal::kFastMpMaxCoefficients];
    double transform_im[internal::kFastMpMaxCoefficients *
                        internal::kFastMpMaxCoefficients];
    if (transform != nullptr) {
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          transform_re[i * n + j] = (*transform)(i, j).real();
          transform_im[i * n + j] = (*transform)(i, j).imag();
        }
      }
      shape.transform_re = transform_re;
      shape.transform_im = transform_im;
    }
    FastMpBatch batch;
    std::uint64_t jacobi_batches = 0;
    std::uint64_t reference_pixels = 0;
    struct Flush {  // counters are added however the loop exits
      const FastMatrixPencil* self;
      const std::uint64_t* jacobi;
      const std::uint64_t* reference;
      ~Flush() {
        self->jacobi_batches_.fetch_add(*jacobi, std::memory_order_relaxed);
        self->reference_pixels_.fetch_add(*reference, std::memory_order_relaxed);
      }
    } flush{this, &jacobi_batches, &reference_pixels};
    for (int begin = 0; begin < count; begin += kFastMpLanes) {
      const int used = std::min(kFastMpLanes, count - begin);
      // Gather to lane-minor layout; unused lanes repeat the last pixel.
      double sum = 0;
      for (int lane = 0; lane < kFastMpLanes; ++lane) {
        const Complex* column = x.col(begin + std::min(lane, used - 1)).data();
        for (int i = 0; i < n; ++i) {
          batch.y_re[i][lane] = column[i].real();
          batch.y_im[i][lane] = column[i].imag();
          sum += std::abs(column[i].real()) + std::abs(column[i].imag());
        }
      }
      if (!std::isfinite(sum)) {
        for (int lane = 0; lane < used; ++lane) {
          Status s = internal::CheckEstimateInput(
              name(), x.col(begin + lane), n, max_paths, max_supported_paths());
          if (!s.ok()) return PixelError(begin + lane, s);
        }
      }
      kernel_(shape, &batch);
      jacobi_batches += batch.jacobi_batches;
      // Pixels whose estimated path count is below max_paths, by count.
      int pending[internal::kFastMpMaxPaths][kFastMpLanes];
      int pending_count[internal::kFastMpMaxPaths] = {};
      for (int lane = 0; lane < used; ++lane) {
        PixelPaths* paths = &out[begin + lane];
        const int p = batch.solved[lane] != 0 ? PathCount(batch, lane, max_paths)
                                              : max_paths;
        if (batch.solved[lane] != 0 && p < max_paths) {
          pending[p][pending_count[p]++] = begin + lane;
        } else if (batch.solved[lane] != 0) {
          Unpack(batch, lane, shape.paths, paths);
        } else {
          ++reference_pixels;
          Status s = ReferenceEstimate(transform, x.col(begin + lane),
                                       max_paths, paths);
          if (!s.ok()) return PixelError(begin + lane, s);
        }
      }
      // Re-solve those with their own count from the same Hankel (same L).
      for (int p = 1; p < max_paths; ++p) {
        if (pending_count[p] == 0) continue;
        FastMpShape sub = shape;
        sub.paths = p;
        FastMpBatch batch2;
        for (int lane = 0; lane < kFastMpLanes; ++lane) {
          const int pixel = pending[p][std::min(lane, pending_count[p] - 1)];
          const Complex* column = x.col(pixel).data();
          for (int i = 0; i < n; ++i) {
            batch2.y_re[i][lane] = column[i].real();
            batch2.y_im[i][lane] = column[i].imag();
          }
        }
        kernel_(sub, &batch2);
        jacobi_batches += batch2.jacobi_batches;
        for (int lane = 0; lane < pending_count[p]; ++lane) {
          const int pixel = pending[p][lane];
          if (batch2.solved[lane] != 0) {
            Unpack(batch2, lane, p, &out[pixel]);
          } else {
            ++reference_pixels;
            Status s =
                ReferenceEstimate(transform, x.col(pixel), max_paths, &out[pixel]);
            if (!s.ok()) return PixelError(pixel, s);
          }
        }
      }
    }
    return Status::Ok();
  }

  // The path-count rule (path_count.h) on the kernel's singular values
  // sqrt(2 lambda_k) of the forward-backward Hankel; max_paths when the
  // count is not estimated.
  int PathCount(const FastMpBatch& batch, int lane, int max_paths) const {
    if (!options_.estimate_path_count) return max_paths;
    double singular[internal::kFastMpMaxPaths];
    for (int k = 0; k < max_paths; ++k) {
      singular[k] = std::sqrt(std::max(2.0 * batch.eigenvalue[k][lane], 0.0));
    }
    return std::max(1, EstimatePathCount(std::span<const double>(singular, max_paths),
                                         max_paths, options_.path_count_threshold));
  }

  Status ReferenceEstimate(const PhasorMatrix* transform,
                           const Eigen::Ref<const PhasorVector>& x,
                           int max_paths,
                           PixelPaths* out) const {
    if (transform == nullptr) return reference_->Estimate(x, max_paths, out);
    const PhasorVector y = (*transform) * x;
    return reference_->Estimate(y, max_paths, out);
  }

  // The kernel's scope; false -> the reference solves.
  bool KernelShape(int max_paths, FastMpShape* shape) const {
    const int n = plan_.size();
    if (n < 2 ||
        n > internal::kFastMpMaxCoefficients ||
        max_paths > internal::kFastMpMaxPaths) {
      return false;
    }
    const int pencil =
        ChoosePencilParameter(options_.pencil_parameter, n, max_paths);
    // Needs noise dimensions beside the signal subspace, and 2 (N-L) >= P.
    if (pencil + 1 <= max_paths || 2 * (n - pencil) < max_paths) return false;
    shape->coefficients = n;
    shape->pencil = pencil;
    shape->paths = max_paths;
    shape->eigenvalues = options_.estimate_path_count;
    return true;
  }

  void Unpack(const FastMpBatch& batch,
              int lane,
              int paths,
              PixelPaths* out) const {
    *out = PixelPaths{};
    out->count = paths;
    for (int k = 0; k < paths; ++k) {
      const double phase =
          std::atan2(batch.root_im[k][lane], batch.root_re[k][lane]);
      out->depth_m[k] = DelayToDepth(
          internal::WrapDelay(phase / step_angular_, shift_period_s_));
      out->amplitude[k] = batch.amplitude[k][lane];
    }
    out->residual = batch.residual[lane];
    SortPathsByDepth(out);
  }

  Status PixelError(int pixel, const Status& s) const {
    return Status(s.code(), "pixel " + std::to_string(pixel) + ": " +
                                s.message());
  }

  FrequencyPlan plan_;
  MatrixPencilOptions options_;
  std::unique_ptr<Estimator> reference_;
  internal::FastMpKernel kernel_ = nullptr;
  const char* isa_ = "generic";
  int step_ = 1;
  double shift_period_s_ = 0;
  double step_angular_ = 0;
  mutable std::atomic<std::uint64_t> pixels_{0};
  mutable std::atomic<std::uint64_t> reference_pixels_{0};
  mutable std::atomic<std::uint64_t> jacobi_batches_{0};
};

}  // namespace

StatusOr<std::unique_ptr<FastMatrixPencilEstimator>>
MakeFastMatrixPencilEstimator(const FrequencyPlan& plan,
                              const MatrixPencilOptions& options) {
  StatusOr<std::unique_ptr<Estimator>> reference =
      MakeMatrixPencilEstimator(plan, options);
  if (!reference.ok()) return reference.status();
  return std::unique_ptr<FastMatrixPencilEstimator>(
      new FastMatrixPencil(plan, options, std::move(*reference)));
}

}  // namespace tof
