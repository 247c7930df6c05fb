#pragma once
// grpc.health.v1.Health/Check against a server.

#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

namespace tof::client {

struct HealthCheckOutcome {
  grpc::Status rpc_status;      // the call itself
  bool serving = false;         // status == SERVING
  std::string serving_status;   // "SERVING", "NOT_SERVING", "UNKNOWN", ...
};

// Checks `service` ("" = the server as a whole) with a deadline of
// deadline_s seconds (> 0). serving is true only for an OK call answering
// SERVING.
HealthCheckOutcome CheckHealth(const std::shared_ptr<grpc::Channel>& channel,
                               const std::string& service,
                               double deadline_s);

}  // namespace tof::client
