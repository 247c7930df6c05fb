#include "tof/client/health.h"

#include <algorithm>
#include <chrono>
#include <thread>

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
    out.serving =
        response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  }
  return out;
}

std::vector<std::string> WaitForServers(
    const std::shared_ptr<grpc::Channel>& channel,
    std::size_t expected,
    double timeout_s) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point end =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(timeout_s));
  auto stub = grpc::health::v1::Health::NewStub(channel);
  std::vector<std::string> servers;
  while (servers.size() < expected && Clock::now() < end) {
    grpc::ClientContext context;
    SetDeadline(
        std::clamp(std::chrono::duration<double>(end - Clock::now()).count(),
                   1e-3,
                   0.5),
        &context);
    grpc::health::v1::HealthCheckResponse response;
    const grpc::Status status = stub->Check(
        &context, grpc::health::v1::HealthCheckRequest(), &response);
    const bool serving =
        status.ok() &&
        response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
    if (serving && std::find(servers.begin(), servers.end(), context.peer()) ==
                       servers.end()) {
      servers.push_back(context.peer());
      continue;  // round robin's next pick may be a server not seen yet
    }
    // The same server again (the others not connected yet) or an error.
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return servers;
}

}  // namespace tof::client
