#pragma once
// The depth-retrieval interface every method implements (baseline, IDFT,
// matrix pencil, ...). An estimator is built once for a frequency plan and
// then called per macro-pixel; Estimate is const and thread-safe, so one
// instance serves every worker thread.

#include <memory>
#include <string_view>

#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/pixel_paths.h"
#include "tof/status.h"

namespace tof {

class Estimator {
 public:
  virtual ~Estimator() = default;
  virtual std::string_view name() const = 0;
  // Largest path count this estimator can return for its plan.
  virtual int max_supported_paths() const = 0;
  // Retrieves up to `max_paths` paths from the coefficients `x` (one per plan
  // entry, plan order) into `out`. Errors: x has the wrong size or holds
  // NaN/Inf, max_paths < 1 or > max_supported_paths().
  virtual Status Estimate(const Eigen::Ref<const PhasorVector>& x,
                          int max_paths,
                          PixelPaths* out) const = 0;
};

// Which estimator, by name; the names are the wire and CLI spellings.
enum class Method { kBaseline, kIdft, kMatrixPencil };
std::string_view MethodName(
    Method method);  // "baseline", "idft", "matrix-pencil"
StatusOr<Method> ParseMethod(std::string_view name);

}  // namespace tof
