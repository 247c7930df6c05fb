#include "tof/wire/calibration_codec.h"

#include <string>

#include "tof/wire/array_codec.h"
#include "tof/wire/stream_config.h"

namespace tof::wire {
namespace {

std::string Join(std::string_view a, std::string_view b) {
  return std::string(a) + "." + std::string(b);
}

bool IsIdChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ||
         (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '-';
}

}  // namespace

bool IsValidCalibrationId(std::string_view id) {
  if (id.empty() || id.size() > kMaxCalibrationIdLength) return false;
  if (id == "." || id == "..") return false;
  for (char c : id) {
    if (!IsIdChar(c)) return false;
  }
  return true;
}

Status ValidateCalibrationId(std::string_view id, std::string_view field) {
  if (IsValidCalibrationId(id)) return Status::Ok();
  std::string shown(id.substr(0, kMaxCalibrationIdLength));
  for (char& c : shown) {
    if (!IsIdChar(c)) c = '?';
  }
  return InvalidArgument(
      std::string(field) + ": \"" + shown +
      (id.size() > kMaxCalibrationIdLength ? "...\"" : "\"") +
      " is not a valid calibration id (1 to 64 characters "
      "of A-Z a-z 0-9 . _ -, not \".\" or \"..\")");
}

StatusOr<CalibrationData> CalibrationFromProto(const v1::Calibration& c,
                                               std::string_view field) {
  CalibrationData data;
  data.id = c.id();
  data.version =
      static_cast<int>(c.version() > 0x7fffffffu ? 0x7fffffffu : c.version());
  StatusOr<FrequencyPlan> plan =
      FrequencyPlanFromProto(c.frequency_plan(), Join(field, "frequency_plan"));
  if (!plan.ok()) return plan.status();
  data.plan = std::move(plan).value();
  const int n = data.plan.size();

  if (!IsAbsent(c.irf_gains())) {
    StatusOr<PhasorVector> g =
        UnpackPhasorVector(c.irf_gains(), Join(field, "irf_gains"), n);
    if (!g.ok()) return g.status();
    data.irf_gains = std::move(g).value();
  }
  if (!IsAbsent(c.compensation())) {
    StatusOr<PhasorMatrix> m =
        UnpackPhasorMatrix(c.compensation(), Join(field, "compensation"), n, n);
    if (!m.ok()) return m.status();
    data.compensation = std::move(m).value();
  }
  if (!IsAbsent(c.pdf_compensation())) {
    StatusOr<PhasorMatrix> m = UnpackPhasorMatrix(
        c.pdf_compensation(), Join(field, "pdf_compensation"), n, n);
    if (!m.ok()) return m.status();
    data.pdf_compensation = std::move(m).value();
  }
  if (!IsAbsent(c.depth_pdf_m())) {
    StatusOr<std::vector<double>> v =
        UnpackFloat64Vector(c.depth_pdf_m(), Join(field, "depth_pdf_m"));
    if (!v.ok()) return v.status();
    data.depth_pdf_m = std::move(v).value();
  }
  if (!IsAbsent(c.depth_pdf())) {
    StatusOr<std::vector<double>> v =
        UnpackFloat64Vector(c.depth_pdf(),
                            Join(field, "depth_pdf"),
                            static_cast<int>(data.depth_pdf_m.size()));
    if (!v.ok()) return v.status();
    data.depth_pdf = std::move(v).value();
  } else if (!data.depth_pdf_m.empty()) {
    return InvalidArgument(
        Join(field, "depth_pdf") + ": absent, but depth_pdf_m has " +
        std::to_string(data.depth_pdf_m.size()) + " entries");
  }
  Status valid = ValidateCalibration(data);
  if (!valid.ok()) {
    return InvalidArgument(std::string(field) + ": " + valid.message());
  }
  return data;
}

void CalibrationToProto(const CalibrationData& data, v1::Calibration* out) {
  out->set_id(data.id);
  out->set_version(static_cast<std::uint32_t>(data.version));
  FrequencyPlanToProto(data.plan, out->mutable_frequency_plan());
  out->clear_irf_gains();
  out->clear_compensation();
  out->clear_pdf_compensation();
  out->clear_depth_pdf_m();
  out->clear_depth_pdf();
  if (data.irf_gains.size() > 0) {
    PackPhasorVector(data.irf_gains, out->mutable_irf_gains());
  }
  if (data.compensation.size() > 0) {
    PackPhasorMatrix(data.compensation, out->mutable_compensation());
  }
  if (data.pdf_compensation.size() > 0) {
    PackPhasorMatrix(data.pdf_compensation, out->mutable_pdf_compensation());
  }
  const Shape pdf_shape = {data.depth_pdf_m.size()};
  if (!data.depth_pdf_m.empty()) {
    (void)PackFloat64(data.depth_pdf_m, pdf_shape, out->mutable_depth_pdf_m());
  }
  if (!data.depth_pdf.empty()) {
    (void)PackFloat64(
        data.depth_pdf, Shape{data.depth_pdf.size()}, out->mutable_depth_pdf());
  }
}

}  // namespace tof::wire
