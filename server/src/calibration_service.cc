#include "tof/server/calibration_service.h"

#include <spdlog/spdlog.h>

#include "tof/self_compensation.h"
#include "tof/server/grpc_status.h"
#include "tof/server/raw_messages.h"
#include "tof/units.h"
#include "tof/wire/array_codec.h"
#include "tof/wire/calibration_codec.h"
#include "tof/wire/stream_config.h"

namespace tof::server {
namespace {

grpc::Status Invalid(std::string message) {
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, std::move(message));
}

}  // namespace

grpc::Status CalibrationFromSweep(const v1::BuildFromSweepRequest& r,
                                  v1::Calibration* out) {
  Status id = wire::ValidateCalibrationId(r.id(), "id");
  if (!id.ok()) return ToGrpcStatus(id);
  StatusOr<FrequencyPlan> plan =
      wire::FrequencyPlanFromProto(r.frequency_plan(), "frequency_plan");
  if (!plan.ok()) return ToGrpcStatus(plan.status());
  const int n = plan->size();
  StatusOr<std::vector<double>> delays =
      wire::UnpackFloat64Vector(r.delays_s(), "delays_s");
  if (!delays.ok()) return ToGrpcStatus(delays.status());
  const int eta = static_cast<int>(delays->size());
  if (eta < n) {
    return Invalid("delays_s: " + std::to_string(eta) +
                   " sweep delays cannot determine an " + std::to_string(n) +
                   " x " + std::to_string(n) +
                   " compensation (need >= " + std::to_string(n) + ")");
  }
  for (int k = 0; k < eta; ++k) {
    const double t = (*delays)[k];
    if (!std::isfinite(t) || t < 0.0) {
      return Invalid("delays_s[" + std::to_string(k) + "]: " +
                     std::to_string(t) + " is not a finite non-negative delay");
    }
  }
  StatusOr<PhasorMatrix> measured =
      wire::UnpackPhasorMatrix(r.measured(), "measured", n, eta);
  if (!measured.ok()) return ToGrpcStatus(measured.status());

  const bool sc = r.kind() == v1::COMPENSATION_KIND_SC ||
                  r.kind() == v1::COMPENSATION_KIND_BOTH;
  const bool pdf_sc = r.kind() == v1::COMPENSATION_KIND_PDF_SC ||
                      r.kind() == v1::COMPENSATION_KIND_BOTH;
  if (!sc && !pdf_sc) {
    return Invalid("kind: " + std::to_string(static_cast<int>(r.kind())) +
                   " is not one of COMPENSATION_KIND_SC, "
                   "COMPENSATION_KIND_PDF_SC, COMPENSATION_KIND_BOTH");
  }
  CalibrationData data;
  data.id = r.id();
  data.plan = *plan;
  if (sc) {
    StatusOr<PhasorMatrix> c = BuildSelfCompensation(*plan, *measured, *delays);
    if (!c.ok()) return Invalid("measured: eq. 19: " + c.status().message());
    data.compensation = std::move(c).value();
  }
  std::vector<double> pdf;
  if (pdf_sc && wire::IsAbsent(r.depth_pdf())) {
    return Invalid(
        "depth_pdf: absent; kinds COMPENSATION_KIND_PDF_SC and "
        "COMPENSATION_KIND_BOTH weight the sweep by it (eq. 21)");
  }
  if (pdf_sc || !wire::IsAbsent(r.depth_pdf())) {
    StatusOr<std::vector<double>> p =
        wire::UnpackFloat64Vector(r.depth_pdf(), "depth_pdf", eta);
    if (!p.ok()) return ToGrpcStatus(p.status());
    pdf = std::move(p).value();
  }
  if (pdf_sc) {
    StatusOr<PhasorMatrix> c =
        BuildPdfSelfCompensation(*plan, *measured, *delays, pdf);
    if (!c.ok()) return Invalid("depth_pdf: eq. 21: " + c.status().message());
    data.pdf_compensation = std::move(c).value();
  }
  if (!pdf.empty()) {
    data.depth_pdf = pdf;
    data.depth_pdf_m.reserve(eta);
    for (double t : *delays) data.depth_pdf_m.push_back(DelayToDepth(t));
  }
  if (!wire::IsAbsent(r.irf_gains())) {
    StatusOr<PhasorVector> g =
        wire::UnpackPhasorVector(r.irf_gains(), "irf_gains", n);
    if (!g.ok()) return ToGrpcStatus(g.status());
    data.irf_gains = std::move(g).value();
  }
  Status valid = ValidateCalibration(data);
  if (!valid.ok()) return Invalid("sweep result: " + valid.message());

  out->Clear();
  wire::CalibrationToProto(data, out);
  out->set_sensor_id(r.sensor_id());
  *out->mutable_metadata() = r.metadata();
  (*out->mutable_metadata())["built_from"] =
      "sweep of " + std::to_string(eta) + " delays";
  return grpc::Status::OK;
}

CalibrationServiceImpl::CalibrationServiceImpl(
    CalibrationStore* store,
    const WriteAuthorizer* authorizer,
    Metrics* metrics,
    WorkerPool* io)
    : store_(store), authorizer_(authorizer), metrics_(metrics), io_(io) {}

grpc::ServerUnaryReactor* CalibrationServiceImpl::PutCalibration(
    grpc::CallbackServerContext* context,
    const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  grpc::ServerUnaryReactor* reactor = nullptr;
  auto* call = RawUnaryCall<v1::PutCalibrationRequest, v1::Calibration>::Start(
      request,
      response,
      "PutCalibration",
      metrics_,
      &reactor,
      authorizer_->Check(*context));
  if (call == nullptr) return reactor;
  io_->Submit([this, call, peer = context->peer()] {
    CalibrationStore::Entry entry;
    grpc::Status s = store_->Put(call->request().calibration(), &entry);
    if (s.ok()) {
      *call->response() = *entry.proto;
      spdlog::info("calibration \"{}\" v{} stored (put by {})",
                   entry.proto->id(),
                   entry.proto->version(),
                   peer);
    }
    call->Finish(s);
  });
  return reactor;
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::GetCalibration(
    grpc::CallbackServerContext* /*context*/,  // reads need no token
    const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  grpc::ServerUnaryReactor* reactor = nullptr;
  auto* call = RawUnaryCall<v1::GetCalibrationRequest, v1::Calibration>::Start(
      request, response, "GetCalibration", metrics_, &reactor);
  if (call == nullptr) return reactor;
  CalibrationStore::Entry entry;
  grpc::Status s =
      store_->Get(call->request().id(), call->request().version(), &entry);
  if (s.ok()) *call->response() = *entry.proto;
  return call->Finish(s);
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::ListCalibrations(
    grpc::CallbackServerContext* /*context*/,  // reads need no token
    const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  grpc::ServerUnaryReactor* reactor = nullptr;
  auto* call =
      RawUnaryCall<v1::ListCalibrationsRequest,
                   v1::ListCalibrationsResponse>::Start(request,
                                                        response,
                                                        "ListCalibrations",
                                                        metrics_,
                                                        &reactor);
  if (call == nullptr) return reactor;
  std::vector<v1::CalibrationSummary> summaries;
  grpc::Status s = store_->List(call->request().id(), &summaries);
  for (auto& summary : summaries) {
    *call->response()->add_calibrations() = std::move(summary);
  }
  return call->Finish(s);
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::DeleteCalibration(
    grpc::CallbackServerContext* context,
    const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  grpc::ServerUnaryReactor* reactor = nullptr;
  auto* call =
      RawUnaryCall<v1::DeleteCalibrationRequest,
                   v1::DeleteCalibrationResponse>::Start(request,
                                                         response,
                                                         "DeleteCalibration",
                                                         metrics_,
                                                         &reactor,
                                                         authorizer_->Check(
                                                             *context));
  if (call == nullptr) return reactor;
  io_->Submit([this, call, peer = context->peer()] {
    const v1::DeleteCalibrationRequest& r = call->request();
    std::uint32_t deleted = 0;
    grpc::Status s = store_->Delete(r.id(), r.version(), &deleted);
    call->response()->set_deleted(deleted);
    if (s.ok()) {
      spdlog::info("calibration \"{}\": {} version(s) deleted by {}",
                   r.id(),
                   deleted,
                   peer);
    }
    call->Finish(s);
  });
  return reactor;
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::BuildFromSweep(
    grpc::CallbackServerContext* context,
    const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  grpc::ServerUnaryReactor* reactor = nullptr;
  auto* call = RawUnaryCall<v1::BuildFromSweepRequest, v1::Calibration>::Start(
      request,
      response,
      "BuildFromSweep",
      metrics_,
      &reactor,
      authorizer_->Check(*context));
  if (call == nullptr) return reactor;
  io_->Submit([this, call, peer = context->peer()] {
    v1::Calibration built;
    grpc::Status s = CalibrationFromSweep(call->request(), &built);
    CalibrationStore::Entry entry;
    if (s.ok()) s = store_->Put(std::move(built), &entry);
    if (s.ok()) {
      *call->response() = *entry.proto;
      spdlog::info("calibration \"{}\" v{} built from a sweep (by {})",
                   entry.proto->id(),
                   entry.proto->version(),
                   peer);
    }
    call->Finish(s);
  });
  return reactor;
}

}  // namespace tof::server
