#include "tof/wire/enums.h"

namespace tof::wire {
namespace {

std::string Unknown(std::string_view field, int value, std::string_view valid) {
  return std::string(field) + ": " +
         (value == 0 ? std::string("unspecified")
                     : "unknown value " + std::to_string(value)) +
         "; expected one of " + std::string(valid);
}

}  // namespace

StatusOr<Method> MethodFromProto(v1::Method method, std::string_view field) {
  switch (method) {
    case v1::METHOD_BASELINE:
      return Method::kBaseline;
    case v1::METHOD_IDFT:
      return Method::kIdft;
    case v1::METHOD_MATRIX_PENCIL:
      return Method::kMatrixPencil;
    default:
      return InvalidArgument(Unknown(
          field, method, "METHOD_BASELINE, METHOD_IDFT, METHOD_MATRIX_PENCIL"));
  }
}

v1::Method MethodToProto(Method method) {
  switch (method) {
    case Method::kBaseline:
      return v1::METHOD_BASELINE;
    case Method::kIdft:
      return v1::METHOD_IDFT;
    case Method::kMatrixPencil:
      return v1::METHOD_MATRIX_PENCIL;
  }
  return v1::METHOD_UNSPECIFIED;
}

StatusOr<Refinement> RefinementFromProto(v1::Refinement refinement,
                                         std::string_view field) {
  switch (refinement) {
    case v1::REFINEMENT_IRF:
      return Refinement::kIrf;
    case v1::REFINEMENT_SC:
      return Refinement::kSelfCompensation;
    case v1::REFINEMENT_PDF_SC:
      return Refinement::kPdfSelfCompensation;
    case v1::REFINEMENT_CADZOW:
      return Refinement::kCadzow;
    case v1::REFINEMENT_POLISH:
      return Refinement::kPolish;
    default:
      return InvalidArgument(Unknown(field,
                                     refinement,
                                     "REFINEMENT_IRF, REFINEMENT_SC, "
                                     "REFINEMENT_PDF_SC, REFINEMENT_CADZOW, "
                                     "REFINEMENT_POLISH"));
  }
}

v1::Refinement RefinementToProto(Refinement refinement) {
  switch (refinement) {
    case Refinement::kIrf:
      return v1::REFINEMENT_IRF;
    case Refinement::kSelfCompensation:
      return v1::REFINEMENT_SC;
    case Refinement::kPdfSelfCompensation:
      return v1::REFINEMENT_PDF_SC;
    case Refinement::kCadzow:
      return v1::REFINEMENT_CADZOW;
    case Refinement::kPolish:
      return v1::REFINEMENT_POLISH;
  }
  return v1::REFINEMENT_UNSPECIFIED;
}

StatusOr<SampleLayout> SampleLayoutFromProto(v1::SampleLayout layout,
                                             std::string_view field) {
  switch (layout) {
    case v1::SAMPLE_LAYOUT_FOUR_TAP:
      return SampleLayout::kFourTap;
    case v1::SAMPLE_LAYOUT_DIFFERENTIAL:
      return SampleLayout::kDifferential;
    default:
      return InvalidArgument(Unknown(
          field, layout, "SAMPLE_LAYOUT_FOUR_TAP, SAMPLE_LAYOUT_DIFFERENTIAL"));
  }
}

v1::SampleLayout SampleLayoutToProto(SampleLayout layout) {
  switch (layout) {
    case SampleLayout::kFourTap:
      return v1::SAMPLE_LAYOUT_FOUR_TAP;
    case SampleLayout::kDifferential:
      return v1::SAMPLE_LAYOUT_DIFFERENTIAL;
  }
  return v1::SAMPLE_LAYOUT_UNSPECIFIED;
}

std::optional<std::string_view> GrpcCodeName(int code) {
  static constexpr std::string_view kNames[] = {
      "OK",
      "CANCELLED",
      "UNKNOWN",
      "INVALID_ARGUMENT",
      "DEADLINE_EXCEEDED",
      "NOT_FOUND",
      "ALREADY_EXISTS",
      "PERMISSION_DENIED",
      "RESOURCE_EXHAUSTED",
      "FAILED_PRECONDITION",
      "ABORTED",
      "OUT_OF_RANGE",
      "UNIMPLEMENTED",
      "INTERNAL",
      "UNAVAILABLE",
      "DATA_LOSS",
      "UNAUTHENTICATED",
  };
  if (code < 0 || code >= static_cast<int>(std::size(kNames))) {
    return std::nullopt;
  }
  return kNames[code];
}

}  // namespace tof::wire
