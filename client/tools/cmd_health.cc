// tof-client health: grpc.health.v1 Check; exit 0 only when SERVING (the
// container HEALTHCHECK relies on it).

#include <iostream>

#include "cli_common.h"
#include "commands.h"
#include "tof/client/health.h"

namespace tof::client::cli {

void AddHealthCommand(CLI::App* app,
                      ConnectionFlags* connection,
                      int* exit_code) {
  auto* cmd = app->add_subcommand(
      "health",
      "Ask the server's grpc.health.v1 service; exit 0 only when SERVING");
  auto service = std::make_shared<std::string>();
  cmd->add_option("--service",
                  *service,
                  "Service name to check (default: the whole server)");
  cmd->callback([=] {
    auto channel = ConnectOrPrint(*connection);
    if (!channel) {
      *exit_code = kExitBadInput;
      return;
    }
    const HealthCheckOutcome outcome =
        CheckHealth(channel, *service, EffectiveDeadline(*connection, 5.0));
    if (!outcome.rpc_status.ok()) {
      PrintError("health check of " + connection->channel.target +
                 " failed: " + GrpcStatusToString(outcome.rpc_status));
      *exit_code = kExitFailure;
      return;
    }
    std::cout << "health target=" << connection->channel.target
              << " service=" << (service->empty() ? "\"\"" : *service)
              << " status=" << outcome.serving_status << "\n";
    *exit_code = outcome.serving ? kExitOk : kExitFailure;
  });
}

}  // namespace tof::client::cli
