#include "tof/refinement_chain.h"

#include <set>
#include <string>
#include <utility>

#include "tof/cadzow.h"

namespace tof {
namespace {

std::string Element(std::size_t i) {
  return "refinements[" + std::to_string(i) + "]";
}

// The calibration field a calibrated refinement reads.
const char* CalibrationField(Refinement r) {
  switch (r) {
    case Refinement::kIrf:
      return "irf_gains";
    case Refinement::kSelfCompensation:
      return "compensation";
    case Refinement::kPdfSelfCompensation:
      return "pdf_compensation";
    case Refinement::kCadzow:
    case Refinement::kPolish:
      break;
  }
  return "";
}

const PhasorMatrix& CompensationOf(const CalibrationData& c, Refinement r) {
  return r == Refinement::kSelfCompensation ? c.compensation
                                            : c.pdf_compensation;
}

bool HasField(const CalibrationData& c, Refinement r) {
  return r == Refinement::kIrf ? c.irf_gains.size() > 0
                               : CompensationOf(c, r).size() > 0;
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
  for (Refinement r : {Refinement::kIrf,
                       Refinement::kSelfCompensation,
                       Refinement::kPdfSelfCompensation,
                       Refinement::kCadzow,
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

Status RefinementChain::Check(const FrequencyPlan& plan,
                              const RefinementSettings& settings,
                              int max_paths) {
  const std::vector<Refinement>& chain = settings.refinements;
  std::set<Refinement> seen;
  for (std::size_t i = 0; i < chain.size(); ++i) {
    const Refinement r = chain[i];
    if (!seen.insert(r).second) {
      return InvalidArgument(Element(i) + ": " +
                             std::string(RefinementName(r)) +
                             " is listed twice");
    }
    if (r == Refinement::kPolish && i + 1 != chain.size()) {
      return InvalidArgument(Element(i) +
                             ": polish works on the estimated paths and must "
                             "be last");
    }
    if (r == Refinement::kCadzow) {
      const Status ok =
          ValidateCadzow(plan, {settings.cadzow_iterations, max_paths});
      if (!ok.ok()) return InvalidArgument(Element(i) + ": " + ok.message());
    }
  }
  if (seen.count(Refinement::kPolish) != 0) {
    const Status ok = ValidatePolishOptions(settings.polish);
    if (!ok.ok()) return InvalidArgument("polish: " + ok.message());
  }
  return Status::Ok();
}

StatusOr<RefinementChain> RefinementChain::Create(
    const FrequencyPlan& plan,
    RefinementSettings settings,
    int max_paths,
    std::shared_ptr<const CalibrationData> calibration) {
  TOF_RETURN_IF_ERROR(Check(plan, settings, max_paths));
  bool needs_calibration = false;
  for (Refinement r : settings.refinements) {
    if (!RefinementNeedsCalibration(r)) continue;
    needs_calibration = true;
    const std::string name(RefinementName(r));
    if (calibration == nullptr) {
      return FailedPrecondition("refinement '" + name +
                                "' needs a calibration, none was given");
    }
    if (!HasField(*calibration, r)) {
      return FailedPrecondition("refinement '" + name + "' needs the " +
                                CalibrationField(r) + " of calibration '" +
                                calibration->id + "', which has none");
    }
  }
  if (needs_calibration) {
    TOF_RETURN_IF_ERROR(ValidateCalibration(*calibration));
    if (!(calibration->plan == plan)) {
      return FailedPrecondition("calibration '" + calibration->id +
                                "' was made for a different frequency plan");
    }
  }
  return RefinementChain(
      std::move(settings), max_paths, std::move(calibration));
}

RefinementChain::RefinementChain(
    RefinementSettings settings,
    int max_paths,
    std::shared_ptr<const CalibrationData> calibration)
    : settings_(std::move(settings)),
      max_paths_(max_paths),
      calibration_(std::move(calibration)) {
  const std::vector<Refinement>& chain = settings_.refinements;
  polish_ = !chain.empty() && chain.back() == Refinement::kPolish;
  // Linear steps compose into one matrix: IRF is diag(1 / g), SC and
  // PDF-SC multiply on the left, in chain order. Folded only when there is
  // no Cadzow (non-linear) and at least one linear step.
  bool linear_step = false;
  for (Refinement r : chain) {
    if (r == Refinement::kCadzow) return;
    linear_step = linear_step || RefinementNeedsCalibration(r);
  }
  if (!linear_step) return;
  const int n = calibration_->plan.size();
  folded_ = PhasorMatrix::Identity(n, n);
  for (Refinement r : chain) {
    if (r == Refinement::kIrf) {
      folded_.array().colwise() /= calibration_->irf_gains.array();
    } else if (r != Refinement::kPolish) {
      folded_ = CompensationOf(*calibration_, r) * folded_;
    }
  }
}

Status RefinementChain::Apply(Eigen::Ref<PhasorMatrix> block,
                              PhasorMatrix* scratch,
                              const Cancellation* cancellation) const {
  const CadzowOptions cadzow{settings_.cadzow_iterations, max_paths_};
  for (Refinement r : settings_.refinements) {
    switch (r) {
      case Refinement::kIrf:
        block.array().colwise() /= calibration_->irf_gains.array();
        break;
      case Refinement::kSelfCompensation:
      case Refinement::kPdfSelfCompensation:
        scratch->resize(block.rows(), block.cols());
        scratch->noalias() = CompensationOf(*calibration_, r) * block;
        block = *scratch;
        break;
      case Refinement::kCadzow:
        for (Eigen::Index i = 0; i < block.cols(); ++i) {
          TOF_RETURN_IF_ERROR(CheckCancelled(cancellation));
          CadzowDenoise(cadzow, block.col(i));
        }
        break;
      case Refinement::kPolish:
        break;  // on the estimates, by the pipeline
    }
  }
  return Status::Ok();
}

}  // namespace tof
