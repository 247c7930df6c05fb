#pragma once
// The refinements of a pipeline (pipeline.h), checked and prepared once:
// linear steps on the coefficients (IRF gains, self-compensation C of
// eq. 19, its PDF-weighted variant of eq. 21), Cadzow denoising
// (Algorithm 1), and polishing of the estimated paths, which comes last.
// Every refinement is applied to each macro-pixel's coefficient vector on
// its own, so a chain runs on any block of columns.

#include <memory>
#include <string_view>
#include <vector>

#include "tof/calibration.h"
#include "tof/cancellation.h"
#include "tof/frequency_plan.h"
#include "tof/path_polish.h"
#include "tof/phasor_cube.h"
#include "tof/status.h"

namespace tof {

enum class Refinement {
  kIrf,                  // divide by the calibration's IRF gains
  kSelfCompensation,     // multiply by the calibration's C (eq. 19)
  kPdfSelfCompensation,  // multiply by the calibration's PDF C (eq. 21)
  kCadzow,               // Algorithm 1, rank = max_paths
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

// What a chain is made of; the names are PipelineConfig's (and
// tof.v1.StreamConfig's) field names, which the errors below start with.
struct RefinementSettings {
  std::vector<Refinement> refinements;  // applied in this order
  int cadzow_iterations = 15;
  PolishOptions polish;  // used when refinements end with kPolish
};

class RefinementChain final {
 public:
  // The rules that need no calibration: each refinement at most once,
  // polish last, Cadzow runnable at rank `max_paths` on `plan`, valid
  // polish options. INVALID_ARGUMENT naming the field: "refinements[1]:
  // cadzow is listed twice", "refinements[0]: polish works on the estimated
  // paths and must be last", "refinements[2]: cadzow: ...", "polish: ...".
  static Status Check(const FrequencyPlan& plan,
                      const RefinementSettings& settings,
                      int max_paths);

  // Check, then every calibrated refinement has its data in `calibration`
  // (FAILED_PRECONDITION naming the refinement and the missing field), the
  // calibration is valid and made for `plan`. `calibration` may be null
  // when no refinement needs it. Builds the folded matrix (folded()).
  static StatusOr<RefinementChain> Create(
      const FrequencyPlan& plan,
      RefinementSettings settings,
      int max_paths,
      std::shared_ptr<const CalibrationData> calibration);

  const std::vector<Refinement>& refinements() const {
    return settings_.refinements;
  }
  // True when the chain ends with polishing the estimates.
  bool polish() const { return polish_; }
  const PolishOptions& polish_options() const { return settings_.polish; }
  const CalibrationData* calibration() const { return calibration_.get(); }

  // The coefficient refinements as one N x N matrix, built once, when they
  // are all linear (no Cadzow) and there is at least one; empty otherwise.
  // A batch kernel applies it in registers instead of calling Apply.
  const PhasorMatrix& folded() const { return folded_; }

  // Applies the coefficient refinements (all but polish) in order to the
  // columns of `block` (N x count). `scratch` is resized as needed for the
  // matrix products. CANCELLED when `cancellation` is cancelled, checked
  // per column during Cadzow (the slow step).
  Status Apply(Eigen::Ref<PhasorMatrix> block,
               PhasorMatrix* scratch,
               const Cancellation* cancellation) const;

 private:
  RefinementChain(RefinementSettings settings,
                  int max_paths,
                  std::shared_ptr<const CalibrationData> calibration);

  RefinementSettings settings_;
  int max_paths_ = 1;
  bool polish_ = false;
  std::shared_ptr<const CalibrationData> calibration_;
  PhasorMatrix folded_;
};

}  // namespace tof
