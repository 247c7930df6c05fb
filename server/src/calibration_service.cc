#include "tof/server/calibration_service.h"

#include <spdlog/spdlog.h>

#include "tof/self_compensation.h"
#include "tof/server/grpc_status.h"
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
                   " x " + std::to_string(n) + " compensation (need >= " +
                   std::to_string(n) + ")");
  }
  for (int k = 0; k < eta; ++k) {
    const double t = (*delays)[k];
    if (!std::isfinite(t) || t < 0.0) {
      return Invalid("delays_s[" + std::to_string(k) + "]: " + std::to_string(t) +
                     " is not a finite non-negative delay");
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
    return Invalid("depth_pdf: absent; kinds COMPENSATION_KIND_PDF_SC and "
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

CalibrationServiceImpl::CalibrationServiceImpl(CalibrationStore* store,
                                               const WriteAuthorizer* authorizer,
                                               Metrics* metrics,
                                               WorkerPool* io)
    : store_(store), authorizer_(authorizer), metrics_(metrics), io_(io) {
  UpdateGauge();
}

void CalibrationServiceImpl::UpdateGauge() {
  metrics_->calibrations().Set(static_cast<double>(store_->version_count()));
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::Done(
    grpc::CallbackServerContext* context,
    std::string_view method,
    grpc::Status status) {
  if (!status.ok()) {
    metrics_->CountRpcError(method, GrpcCodeName(status.error_code()));
  }
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(std::move(status));
  return reactor;
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::PutCalibration(
    grpc::CallbackServerContext* context,
    const v1::PutCalibrationRequest* request,
    v1::Calibration* response) {
  grpc::Status auth = authorizer_->Check(*context);
  if (!auth.ok()) return Done(context, "PutCalibration", auth);
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  io_->Submit([this, request, response, reactor, peer = context->peer()] {
    CalibrationStore::Entry entry;
    grpc::Status s = store_->Put(request->calibration(), &entry);
    if (s.ok()) {
      *response = *entry.proto;
      UpdateGauge();
      spdlog::info("calibration \"{}\" v{} stored (put by {})",
                   entry.proto->id(), entry.proto->version(), peer);
    } else {
      metrics_->CountRpcError("PutCalibration", GrpcCodeName(s.error_code()));
    }
    reactor->Finish(s);
  });
  return reactor;
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::GetCalibration(
    grpc::CallbackServerContext* context,
    const v1::GetCalibrationRequest* request,
    v1::Calibration* response) {
  CalibrationStore::Entry entry;
  grpc::Status s = store_->Get(request->id(), request->version(), &entry);
  if (s.ok()) *response = *entry.proto;
  return Done(context, "GetCalibration", s);
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::ListCalibrations(
    grpc::CallbackServerContext* context,
    const v1::ListCalibrationsRequest* request,
    v1::ListCalibrationsResponse* response) {
  std::vector<v1::CalibrationSummary> summaries;
  grpc::Status s = store_->List(request->id(), &summaries);
  for (auto& summary : summaries) {
    *response->add_calibrations() = std::move(summary);
  }
  return Done(context, "ListCalibrations", s);
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::DeleteCalibration(
    grpc::CallbackServerContext* context,
    const v1::DeleteCalibrationRequest* request,
    v1::DeleteCalibrationResponse* response) {
  grpc::Status auth = authorizer_->Check(*context);
  if (!auth.ok()) return Done(context, "DeleteCalibration", auth);
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  io_->Submit([this, request, response, reactor, peer = context->peer()] {
    std::uint32_t deleted = 0;
    grpc::Status s = store_->Delete(request->id(), request->version(), &deleted);
    response->set_deleted(deleted);
    UpdateGauge();
    if (s.ok()) {
      spdlog::info("calibration \"{}\": {} version(s) deleted by {}",
                   request->id(), deleted, peer);
    } else {
      metrics_->CountRpcError("DeleteCalibration", GrpcCodeName(s.error_code()));
    }
    reactor->Finish(s);
  });
  return reactor;
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::BuildFromSweep(
    grpc::CallbackServerContext* context,
    const v1::BuildFromSweepRequest* request,
    v1::Calibration* response) {
  grpc::Status auth = authorizer_->Check(*context);
  if (!auth.ok()) return Done(context, "BuildFromSweep", auth);
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  io_->Submit([this, request, response, reactor, peer = context->peer()] {
    v1::Calibration built;
    grpc::Status s = CalibrationFromSweep(*request, &built);
    CalibrationStore::Entry entry;
    if (s.ok()) s = store_->Put(std::move(built), &entry);
    if (s.ok()) {
      *response = *entry.proto;
      UpdateGauge();
      spdlog::info("calibration \"{}\" v{} built from a sweep (by {})",
                   entry.proto->id(), entry.proto->version(), peer);
    } else {
      metrics_->CountRpcError("BuildFromSweep", GrpcCodeName(s.error_code()));
    }
    reactor->Finish(s);
  });
  return reactor;
}

}  // namespace tof::server
