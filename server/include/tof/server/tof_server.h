#pragma once
// The whole server in one object, so tests run the same server in-process:
// calibration store, worker pool, metrics, both services, health checking
// (grpc.health.v1) and server reflection, on one gRPC listening port.
//
//   std::unique_ptr<TofServer> server;
//   Status s = TofServer::Start(options, &server);   // options.listen may
//   ... server->port() ...                            //   use port 0
//   server->Shutdown(std::chrono::seconds(10));

#include <grpcpp/server.h>

#include <chrono>
#include <memory>
#include <mutex>
#include <string>

#include "tof/server/auth.h"
#include "tof/server/calibration_service.h"
#include "tof/server/calibration_store.h"
#include "tof/server/in_flight_budget.h"
#include "tof/server/metrics.h"
#include "tof/server/options.h"
#include "tof/server/reconstruction_service.h"
#include "tof/status.h"
#include "tof/worker_pool.h"

namespace tof::server {

// The project version (CMake PROJECT_VERSION), also in tof_build_info.
const char* ServerVersion();

class TofServer final {
 public:
  // Opens the calibration store, starts the metrics endpoint (unless
  // options.metrics_listen is empty), binds options.listen and starts
  // serving. options.token must already be resolved (see ResolveToken).
  // Errors name the flag at fault (bind failures, unreadable TLS files).
  static Status Start(const ServerOptions& options,
                      std::unique_ptr<TofServer>* out);
  ~TofServer();  // Shutdown(0) if still running
  TofServer(const TofServer&) = delete;
  TofServer& operator=(const TofServer&) = delete;

  int port() const { return port_; }  // the bound gRPC port
  int metrics_port() const { return metrics_->exposer_port(); }
  bool tls() const { return tls_; }

  // Health goes NOT_SERVING, Reconstruct streams drain (they stop reading,
  // answer what they read and end with UNAVAILABLE "tof-server draining";
  // reconstruction_service.h), gRPC refuses new RPCs and sends GOAWAY,
  // running RPCs get `grace` to finish and are cancelled after it; then the
  // worker pools drain. Idempotent; safe from any thread except a gRPC
  // reaction.
  void Shutdown(std::chrono::duration<double> grace);

  Metrics& metrics() { return *metrics_; }
  CalibrationStore& store() { return *store_; }
  const ReconstructionStats& stats() const { return reconstruction_->stats(); }
  unsigned worker_count() const { return pool_->size(); }
  const InFlightBudget& budget() const { return *budget_; }
  // --max-streams in effect (derived from the memory limit when 0).
  unsigned max_streams() const { return max_streams_; }

 private:
  TofServer() = default;
  // tof_calibrations and the health statuses from the store and the drain.
  void UpdateHealthAndGauge();

  ServerOptions options_;
  std::unique_ptr<Metrics> metrics_;
  std::unique_ptr<CalibrationStore> store_;
  std::unique_ptr<WriteAuthorizer> authorizer_;
  std::unique_ptr<WorkerPool> pool_;
  std::unique_ptr<WorkerPool> io_pool_;
  std::unique_ptr<InFlightBudget> budget_;  // outlives every stream
  unsigned max_streams_ = 0;
  std::unique_ptr<ReconstructionService> reconstruction_;
  std::unique_ptr<CalibrationServiceImpl> calibration_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
  bool tls_ = false;
  std::mutex shutdown_mu_;
  bool shut_down_ = false;
  std::mutex health_mu_;  // guards server_'s health service and draining_
  bool draining_ = false;
};

}  // namespace tof::server
