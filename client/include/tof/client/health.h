#pragma once
// grpc.health.v1.Health/Check against a server.

#include <grpcpp/grpcpp.h>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace tof::client {

struct HealthCheckOutcome {
  grpc::Status rpc_status;     // the call itself
  bool serving = false;        // status == SERVING
  std::string serving_status;  // "SERVING", "NOT_SERVING", "UNKNOWN", ...
};

// Checks `service` ("" = the server as a whole) with a deadline of
// deadline_s seconds (> 0). serving is true only for an OK call answering
// SERVING.
HealthCheckOutcome CheckHealth(const std::shared_ptr<grpc::Channel>& channel,
                               const std::string& service,
                               double deadline_s);

// Round robin spreads new calls only over the servers whose connections are
// up, and on a new channel the first connection comes up milliseconds (on a
// loaded machine, hundreds of them) before the others: streams opened at
// once would all land on it. Calls Health/Check on `channel` until
// `expected` distinct servers (gRPC peers) have answered SERVING or
// `timeout_s` has passed; returns the servers that did, in the order they
// first answered (fewer than `expected` on timeout).
std::vector<std::string> WaitForServers(
    const std::shared_ptr<grpc::Channel>& channel,
    std::size_t expected,
    double timeout_s);

}  // namespace tof::client
