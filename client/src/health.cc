#include "tof/client/health.h"

#include "grpc/health/v1/health.grpc.pb.h"
#include "tof/client/channel.h"

namespace tof::client {

HealthCheckOutcome CheckHealth(const std::shared_ptr<grpc::Channel>& channel,
                               const std::string& service,
                               double deadline_s) {
  auto stub = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext context;
  SetDeadline(deadline_s, &context);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  HealthCheckOutcome out;
  out.rpc_status = stub->Check(&context, request, &response);
  if (out.rpc_status.ok()) {
    out.serving_status =
        grpc::health::v1::HealthCheckResponse::ServingStatus_Name(
            response.status());
    out.serving = response.status() ==
                  grpc::health::v1::HealthCheckResponse::SERVING;
  }
  return out;
}

}  // namespace tof::client
