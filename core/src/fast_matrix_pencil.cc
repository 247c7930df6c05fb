#include "tof/fast_matrix_pencil.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>

#include "estimator_support.h"
#include "fast_matrix_pencil_kernel.h"
#include "kernel_isa.h"
#include "tof/path_count.h"
#include "tof/units.h"

namespace tof {
namespace internal {

FastMpKernel SelectFastMpKernel(const char** isa_name) {
  const KernelIsa isa = SelectKernelIsa();
  *isa_name = KernelIsaName(isa);
  switch (isa) {
    case KernelIsa::kAvx512:
      return &FastMpKernelAvx512;
    case KernelIsa::kAvx2:
      return &FastMpKernelAvx2;
    case KernelIsa::kGeneric:
      break;
  }
  return &FastMpKernelGeneric;
}

}  // namespace internal

namespace {

using internal::FastMpBatch;
using internal::FastMpShape;
using internal::kFastMpLanes;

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
    s.exact_eigensolver_batches =
        jacobi_batches_.load(std::memory_order_relaxed);
    return s;
  }

  Status Estimate(const Eigen::Ref<const PhasorVector>& x,
                  int max_paths,
                  PixelPaths* out) const override {
    TOF_RETURN_IF_ERROR(internal::CheckEstimateInput(
        name(), x, plan_.size(), max_paths, max_supported_paths()));
    // One pixel costs a whole batch (the lanes repeat it). x is contiguous
    // (Ref's default inner stride is 1), so it is viewed, not copied.
    const Eigen::Map<const PhasorMatrix> one(x.data(), x.size(), 1);
    return Batch(
        nullptr, one, max_paths, std::span<PixelPaths>(out, 1), nullptr);
  }

  Status EstimateBatch(const Eigen::Ref<const PhasorMatrix>& x,
                       int max_paths,
                       std::span<PixelPaths> out) const override {
    return Batch(nullptr, x, max_paths, out, nullptr);
  }

  Status EstimateBatchTransformed(const PhasorMatrix& transform,
                                  const Eigen::Ref<const PhasorMatrix>& x,
                                  int max_paths,
                                  std::span<PixelPaths> out,
                                  Complex* transformed) const override {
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
    return Batch(&transform, x, max_paths, out, transformed);
  }

 private:
  // `transformed`: see EstimateBatchTransformed (null: not wanted).
  Status Batch(const PhasorMatrix* transform,
               const Eigen::Ref<const PhasorMatrix>& x,
               int max_paths,
               std::span<PixelPaths> out,
               Complex* transformed) const {
    const int n = plan_.size();
    if (x.rows() != n) {
      return InvalidArgument(
          std::string(name()) + ": expected " + std::to_string(n) +
          " coefficients (rows) per pixel, got " + std::to_string(x.rows()));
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
      if (transformed != nullptr) {
        Eigen::Map<PhasorMatrix> product(transformed, n, count);
        if (transform != nullptr) {
          product.noalias() = *transform * x;
        } else {
          product = x;
        }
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
    Passes passes(this, shape, transform, x, max_paths, out);
    FastMpBatch batch;
    for (int begin = 0; begin < count; begin += kFastMpLanes) {
      const int used = std::min(kFastMpLanes, count - begin);
      // Gather to lane-minor layout; unused lanes repeat the last pixel.
      double sum = 0;
      int pixel[kFastMpLanes];
      for (int lane = 0; lane < kFastMpLanes; ++lane) {
        pixel[lane] = begin + std::min(lane, used - 1);
        const Complex* column = x.col(pixel[lane]).data();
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
      if (transformed != nullptr) {
        for (int lane = 0; lane < used; ++lane) {
          Complex* column =
              transformed + static_cast<std::ptrdiff_t>(n) * (begin + lane);
          for (int i = 0; i < n; ++i) {
            column[i] = Complex(batch.y_re[i][lane], batch.y_im[i][lane]);
          }
        }
      }
      TOF_RETURN_IF_ERROR(passes.Dispatch(batch, max_paths, pixel, used));
    }
    return passes.Drain();
  }

  // The kernel passes after the first one, for the pixels it left: those
  // whose path count is below the P solved for (re-solved with their count
  // on the same Hankel, same L, as the reference does), and those whose
  // subspace iteration did not converge (the iteration resumed from where it
  // stopped, then, if still unconverged, the exact eigensolver). Pixels are
  // gathered by kind across the whole call, so the extra passes run on full
  // 8-lane batches; they carry the coefficients the first pass solved for
  // (transform already applied).
  class Passes {
   public:
    Passes(const FastMatrixPencil* self,
           const FastMpShape& first,
           const PhasorMatrix* transform,
           const Eigen::Ref<const PhasorMatrix>& x,
           int max_paths,
           std::span<PixelPaths> out)
        : self_(self),
          shape_(first),
          transform_(transform),
          x_(x),
          max_paths_(max_paths),
          out_(out) {
      shape_.transform_re = nullptr;
      shape_.transform_im = nullptr;
      for (int p = 1; p <= internal::kFastMpMaxPaths; ++p) {
        for (Kind kind : {Kind::kIterate, Kind::kResume, Kind::kExact}) {
          queue(p, kind).paths = p;
          queue(p, kind).kind = kind;
        }
      }
    }
    ~Passes() {
      self_->jacobi_batches_.fetch_add(exact_batches_,
                                       std::memory_order_relaxed);
      self_->reference_pixels_.fetch_add(reference_pixels_,
                                         std::memory_order_relaxed);
    }

    // Takes the results of a kernel call of `kind` with `paths` paths on the
    // pixels pixel[0..used).
    Status Dispatch(const FastMpBatch& batch,
                    int paths,
                    const int* pixel,
                    int used,
                    bool resumed = false) {
      for (int lane = 0; lane < used; ++lane) {
        const int p = pixel[lane];
        if (batch.solved[lane] != 0) {
          const int found = self_->PathCount(batch, lane, paths);
          if (found < paths) {
            TOF_RETURN_IF_ERROR(Enqueue(found, Kind::kIterate, p, batch, lane));
          } else {
            self_->Unpack(batch, lane, paths, &out_[p]);
          }
        } else if (batch.count_bound[lane] < paths) {
          const int bound = static_cast<int>(batch.count_bound[lane]);
          TOF_RETURN_IF_ERROR(Enqueue(bound, Kind::kIterate, p, batch, lane));
        } else if (batch.unconverged[lane] != 0) {
          // Resumed only with the path count on: the lane then has P paths by
          // the rule, just a small eigen-gap (a weak last path), which more
          // iterations close. With a fixed P an unconverged lane typically
          // has fewer paths than P: clustered noise eigenvalues, where only
          // the exact eigensolver gives the reference's subspace.
          const bool resume = !resumed && self_->options_.estimate_path_count;
          TOF_RETURN_IF_ERROR(Enqueue(
              paths, resume ? Kind::kResume : Kind::kExact, p, batch, lane));
        } else {
          ++reference_pixels_;
          Status s = self_->ReferenceEstimate(
              transform_, x_.col(p), max_paths_, &out_[p]);
          if (!s.ok()) return self_->PixelError(p, s);
        }
      }
      return Status::Ok();
    }

    // Runs every partly filled pass. A pass only feeds passes with fewer
    // paths, or a later kind (iterate -> resume -> exact) with the same
    // paths, so one sweep in this order leaves nothing behind.
    Status Drain() {
      for (int p = max_paths_; p >= 1; --p) {
        for (Kind kind : {Kind::kIterate, Kind::kResume, Kind::kExact}) {
          Queue& q = queue(p, kind);
          if (q.size > 0) TOF_RETURN_IF_ERROR(Run(q));
        }
      }
      return Status::Ok();
    }

   private:
    enum class Kind { kIterate, kResume, kExact };
    struct Queue {
      int paths = 0;
      Kind kind = Kind::kIterate;
      int size = 0;
      int pixel[kFastMpLanes];
      FastMpBatch batch;
    };

    Queue& queue(int paths, Kind kind) {
      return queues_[paths - 1][static_cast<int>(kind)];
    }

    // Lanes with fewer paths than the first pass come from a call with more
    // paths (> 1) on the same coefficients and Hankel, which kept S and its
    // iterate exactly when the first pass did.
    bool ReusesGram(const Queue& q) const {
      return q.kind == Kind::kIterate && q.paths < max_paths_ &&
             internal::FastMpKeepsGram(shape_);
    }
    int GramEntries() const {
      const int n = shape_.pencil + 1;
      return n * (n + 1) / 2;
    }

    Status Enqueue(
        int paths, Kind kind, int pixel, const FastMpBatch& from, int lane) {
      Queue& q = queue(paths, kind);
      const int n = shape_.coefficients;
      for (int i = 0; i < n; ++i) {
        q.batch.y_re[i][q.size] = from.y_re[i][lane];
        q.batch.y_im[i][q.size] = from.y_im[i][lane];
      }
      // A resumed lane continues its iterate; a lane with fewer paths than
      // the call it comes from starts from that call's leading columns and
      // reuses its S (FastMpShape::reuse_gram).
      if (kind == Kind::kResume || ReusesGram(q)) {
        for (int k = 0; k < paths; ++k) {
          for (int i = 0; i <= shape_.pencil; ++i) {
            q.batch.basis[k][i][q.size] = from.basis[k][i][lane];
          }
        }
      }
      if (ReusesGram(q)) {
        for (int e = 0; e < GramEntries(); ++e) {
          q.batch.gram[e][q.size] = from.gram[e][lane];
        }
      }
      q.pixel[q.size++] = pixel;
      return q.size == kFastMpLanes ? Run(q) : Status::Ok();
    }

    Status Run(Queue& q) {
      const int used = q.size;
      const int n = shape_.coefficients;
      for (int lane = used; lane < kFastMpLanes; ++lane) {
        for (int i = 0; i < n; ++i) {
          q.batch.y_re[i][lane] = q.batch.y_re[i][used - 1];
          q.batch.y_im[i][lane] = q.batch.y_im[i][used - 1];
        }
        const bool basis = q.kind == Kind::kResume || ReusesGram(q);
        for (int k = 0; basis && k < q.paths; ++k) {
          for (int i = 0; i <= shape_.pencil; ++i) {
            q.batch.basis[k][i][lane] = q.batch.basis[k][i][used - 1];
          }
        }
        for (int e = 0; ReusesGram(q) && e < GramEntries(); ++e) {
          q.batch.gram[e][lane] = q.batch.gram[e][used - 1];
        }
      }
      FastMpShape shape = shape_;
      shape.paths = q.paths;
      shape.resume = q.kind == Kind::kResume;
      shape.exact = q.kind == Kind::kExact;
      shape.reuse_gram = ReusesGram(q);
      self_->kernel_(shape, &q.batch);
      exact_batches_ += shape.exact ? 1 : 0;
      // Dispatch never feeds q itself (see Drain), so q is reset after.
      Status s = Dispatch(q.batch, q.paths, q.pixel, used, shape.resume);
      q.size = 0;
      return s;
    }

    const FastMatrixPencil* self_;
    FastMpShape shape_;  // of the first pass, without the transform
    const PhasorMatrix* transform_;
    const Eigen::Ref<const PhasorMatrix>& x_;
    const int max_paths_;
    std::span<PixelPaths> out_;
    Queue queues_[internal::kFastMpMaxPaths][3];
    std::uint64_t exact_batches_ = 0;
    std::uint64_t reference_pixels_ = 0;
  };

  // The path-count rule (path_count.h) on the kernel's singular values
  // sqrt(2 lambda_k) of the forward-backward Hankel; max_paths when the
  // count is not estimated.
  int PathCount(const FastMpBatch& batch, int lane, int max_paths) const {
    if (!options_.estimate_path_count) return max_paths;
    double singular[internal::kFastMpMaxPaths];
    for (int k = 0; k < max_paths; ++k) {
      singular[k] = std::sqrt(std::max(2.0 * batch.eigenvalue[k][lane], 0.0));
    }
    return std::max(
        1,
        EstimatePathCount(std::span<const double>(singular, max_paths),
                          max_paths,
                          options_.path_count_threshold));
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
    if (n < 2 || n > internal::kFastMpMaxCoefficients ||
        max_paths > internal::kFastMpMaxPaths) {
      return false;
    }
    const int pencil = internal::ChoosePencilParameter(
        options_.pencil_parameter, n, max_paths);
    // Needs noise dimensions beside the signal subspace, and 2 (N-L) >= P.
    if (pencil + 1 <= max_paths || 2 * (n - pencil) < max_paths) return false;
    shape->coefficients = n;
    shape->pencil = pencil;
    shape->paths = max_paths;
    shape->eigenvalues = options_.estimate_path_count;
    shape->count_threshold = options_.path_count_threshold;
    return true;
  }

  void Unpack(const FastMpBatch& batch,
              int lane,
              int paths,
              PixelPaths* out) const {
    // Writes the entries this estimator can use (kFastMpMaxPaths) and leaves
    // the rest of *out alone (a 272-byte clear per pixel showed in profiles).
    for (int k = paths; k < internal::kFastMpMaxPaths; ++k) {
      out->depth_m[k] = 0;
      out->amplitude[k] = 0;
    }
    out->count = paths;
    for (int k = 0; k < paths; ++k) {
      out->depth_m[k] = DelayToDepth(internal::WrapDelay(
          batch.root_phase[k][lane] / step_angular_, shift_period_s_));
      out->amplitude[k] = batch.amplitude[k][lane];
    }
    out->residual = batch.residual[lane];
    SortPathsByDepth(out);
  }

  Status PixelError(int pixel, const Status& s) const {
    return Status(s.code(),
                  "pixel " + std::to_string(pixel) + ": " + s.message());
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
