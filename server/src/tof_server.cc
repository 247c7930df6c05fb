#include "tof/server/tof_server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>
#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server_builder.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <climits>
#include <cstdio>
#include <thread>

#include "tof/fast_polish.h"
#include "tof/server/calibration_store_factory.h"

#ifndef TOF_VERSION
#define TOF_VERSION "unknown"
#endif

namespace tof::server {
namespace {

constexpr char kReconstructionService[] = "tof.v1.Reconstruction";
constexpr char kCalibrationService[] = "tof.v1.CalibrationService";

Status MakeCredentials(const ServerOptions& o,
                       std::shared_ptr<grpc::ServerCredentials>* creds) {
  if (o.tls_cert.empty()) {
    *creds = grpc::InsecureServerCredentials();
    return Status::Ok();
  }
  StatusOr<std::string> cert = ReadTextFile(o.tls_cert);
  if (!cert.ok())
    return InvalidArgument("--tls-cert: " + cert.status().message());
  StatusOr<std::string> key = ReadTextFile(o.tls_key);
  if (!key.ok()) return InvalidArgument("--tls-key: " + key.status().message());
  grpc::SslServerCredentialsOptions ssl(
      o.tls_client_ca.empty()
          ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
          : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  if (!o.tls_client_ca.empty()) {
    StatusOr<std::string> ca = ReadTextFile(o.tls_client_ca);
    if (!ca.ok())
      return InvalidArgument("--tls-client-ca: " + ca.status().message());
    ssl.pem_root_certs = *ca;
  }
  ssl.pem_key_cert_pairs.push_back({*key, *cert});
  *creds = grpc::SslServerCredentials(ssl);
  return Status::Ok();
}

// The shortest interval between a client's keepalive pings the server
// accepts (half the clients' default 20 s).
constexpr int kMinClientPingIntervalMs = 10'000;

// A duration in seconds as a gRPC channel argument in milliseconds.
int Milliseconds(double seconds) {
  return static_cast<int>(
      std::clamp(seconds * 1000.0, 0.0, static_cast<double>(INT_MAX)));
}

std::string Mebibytes(std::uint64_t bytes) {
  char buf[32];
  std::snprintf(buf,
                sizeof(buf),
                "%.0f MiB",
                static_cast<double>(bytes) / static_cast<double>(kMebibyte));
  return buf;
}

}  // namespace

const char* ServerVersion() { return TOF_VERSION; }

Status TofServer::Start(const ServerOptions& options,
                        std::unique_ptr<TofServer>* out) {
  TOF_RETURN_IF_ERROR(ValidateServerOptions(options));
  std::unique_ptr<TofServer> s(new TofServer());
  s->options_ = options;
  // Both batch kernels (matrix pencil, polishing) use the same dispatcher;
  // it is asked once, for the metrics and the start-up log.
  const std::string kernels(PolishBatchKernelIsa());
  s->metrics_ = std::make_unique<Metrics>(ServerVersion(), kernels);
  if (!options.metrics_listen.empty()) {
    TOF_RETURN_IF_ERROR(s->metrics_->StartExposer(options.metrics_listen));
  }
  TOF_RETURN_IF_ERROR(ResolveCalibrationStore(&s->options_));
  CalibrationStoreMetrics store_metrics;
  store_metrics.up = &s->metrics_->calibration_store_up();
  store_metrics.write_seconds = &s->metrics_->calibration_store_write_seconds();
  store_metrics.notify_lag_seconds =
      &s->metrics_->calibration_store_notify_lag_seconds();
  grpc::Status opened = OpenCalibrationStore(
      s->options_.calibration_store, store_metrics, &s->store_);
  if (!opened.ok()) {
    return InvalidArgument("--calibration-store: " + opened.error_message());
  }
  s->authorizer_ = std::make_unique<WriteAuthorizer>(
      options.token, options.allow_unauthenticated_writes);
  s->pool_ = std::make_unique<WorkerPool>(options.workers);
  const std::size_t inline_max =
      InlineFrameSubpixels(options, s->pool_->size());
  s->io_pool_ = std::make_unique<WorkerPool>(1);
  TOF_RETURN_IF_ERROR(ResolveAdmission(&s->options_));
  s->max_streams_ = s->options_.max_streams;
  s->budget_ = std::make_unique<InFlightBudget>(s->options_.max_in_flight_bytes,
                                                s->metrics_.get());
  SessionLimits limits;
  limits.max_in_flight = options.max_in_flight;
  limits.max_message_bytes = options.max_message_bytes;
  limits.max_cadzow_pixel_iterations = options.max_cadzow_pixel_iterations;
  s->reconstruction_ =
      std::make_unique<ReconstructionService>(s->store_.get(),
                                              s->pool_.get(),
                                              s->metrics_.get(),
                                              s->budget_.get(),
                                              limits,
                                              inline_max,
                                              s->max_streams_);
  s->calibration_ =
      std::make_unique<CalibrationServiceImpl>(s->store_.get(),
                                               s->authorizer_.get(),
                                               s->metrics_.get(),
                                               s->io_pool_.get());

  std::shared_ptr<grpc::ServerCredentials> creds;
  TOF_RETURN_IF_ERROR(MakeCredentials(options, &creds));
  s->tls_ = !options.tls_cert.empty();

  static std::once_flag plugins;
  std::call_once(plugins, [] {
    grpc::EnableDefaultHealthCheckService(true);
    grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  });
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen, creds, &s->port_);
  // gRPC sets SO_REUSEPORT by default, so a second server on the same port
  // would start and silently take part of the first one's connections.
  // Without it the second gets "cannot listen on this address".
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  const int max_bytes = static_cast<int>(
      std::min<std::size_t>(options.max_message_bytes, INT_MAX));
  builder.SetMaxReceiveMessageSize(max_bytes);
  builder.SetMaxSendMessageSize(max_bytes);
  grpc::ResourceQuota quota("tof-server");
  quota.Resize(static_cast<std::size_t>(GrpcBufferQuotaBytes(
      s->options_.max_in_flight_bytes, options.max_message_bytes)));
  builder.SetResourceQuota(quota);
  // No BDP probing on the server's side: its HTTP/2 receive windows then
  // follow what the streams read (so --max-in-flight-bytes holds clients
  // back) instead of growing to the link's bandwidth-delay product, which
  // let 64 slow 1024 x 1024 streams buffer 3 GiB in gRPC without the quota
  // and made the quota end streams with RESOURCE_EXHAUSTED with it.
  builder.AddChannelArgument(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  // Clients send HTTP/2 keepalive pings (tof-client: every 20 s,
  // ClientOptions::keepalive_time_s) also on a stream that is idle between
  // frames; gRPC's default would count pings more often than every 5 min as
  // abuse and close the connection with GOAWAY "too_many_pings".
  builder.AddChannelArgument(
      GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS,
      kMinClientPingIntervalMs);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  if (options.max_connection_age_s > 0) {
    builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_MS,
                               Milliseconds(options.max_connection_age_s));
    builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS,
                               Milliseconds(options.grace_period_s));
  }
  builder.RegisterService(s->reconstruction_.get());
  builder.RegisterService(s->calibration_.get());
  s->server_ = builder.BuildAndStart();
  if (!s->server_ || s->port_ == 0) {
    s->server_.reset();
    return InvalidArgument("--listen " + options.listen +
                           ": cannot listen on this address");
  }
  // From here on the store's changes reach the gauge and the health status.
  TofServer* self = s.get();
  s->store_->SetObserver([self] { self->UpdateHealthAndGauge(); });
  s->UpdateHealthAndGauge();
  const std::string inline_frames =
      inline_max == 0 ? "every frame on them"
                      : "frames up to " + std::to_string(inline_max) +
                            " subpixels on the gRPC threads";
  spdlog::info(
      "tof-server {} listening on {} (port {}, {}), metrics on {}, {} workers "
      "({}), "
      "max {} frames in flight per stream, max message {} bytes, "
      "calibrations in {} ({} versions{}), calibration writes {}",
      ServerVersion(),
      options.listen,
      s->port_,
      s->tls_ ? (options.tls_client_ca.empty() ? "TLS" : "mutual TLS")
              : "plaintext",
      options.metrics_listen.empty() ? "(disabled)" : options.metrics_listen,
      s->pool_->size(),
      inline_frames,
      options.max_in_flight,
      options.max_message_bytes,
      s->store_->description(),
      s->store_->version_count(),
      s->store_->writable() ? "" : ", not reachable now",
      !options.token.empty()                 ? "need the bearer token"
      : options.allow_unauthenticated_writes ? "are open (unauthenticated)"
                                             : "are disabled (no token)");
  spdlog::info(
      "admission: at most {} Reconstruct streams, {} of frames in flight "
      "(gRPC buffer quota {}){}; connections {}",
      s->max_streams_,
      Mebibytes(s->options_.max_in_flight_bytes),
      Mebibytes(GrpcBufferQuotaBytes(s->options_.max_in_flight_bytes,
                                     options.max_message_bytes)),
      s->options_.memory_limit_source.empty()
          ? ""
          : ", defaults from the memory limit " +
                Mebibytes(s->options_.memory_limit_bytes) + " (" +
                s->options_.memory_limit_source + ")",
      options.max_connection_age_s > 0
          ? "get GOAWAY after " + std::to_string(options.max_connection_age_s) +
                " s (+-10 %)"
          : "have no maximum age");
  spdlog::info(
      "fast kernels: {} variant (the widest this CPU runs of "
      "generic, avx2, avx512; TOF_FAST_MP_ISA caps it)",
      kernels);
  *out = std::move(s);
  return Status::Ok();
}

void TofServer::Shutdown(std::chrono::duration<double> grace) {
  std::lock_guard<std::mutex> lock(shutdown_mu_);
  if (shut_down_) return;
  shut_down_ = true;
  if (server_) {
    spdlog::info(
        "shutting down: health NOT_SERVING, Reconstruct streams "
        "draining, {:.1f} s grace for running RPCs",
        grace.count());
    {
      std::lock_guard<std::mutex> health_lock(health_mu_);
      draining_ = true;
    }
    UpdateHealthAndGauge();
    reconstruction_->Drain();
    const auto deadline =
        std::chrono::system_clock::now() +
        std::chrono::duration_cast<std::chrono::system_clock::duration>(grace);
    server_->Shutdown(deadline);
  }
  // Queued frames of finished streams are dropped quickly (their streams are
  // cancelled); the pools drain, then the services can go.
  io_pool_.reset();
  pool_.reset();
  if (store_) store_->SetObserver(nullptr);
  {
    std::lock_guard<std::mutex> health_lock(health_mu_);
    server_.reset();
  }
  spdlog::info("shutdown complete");
}

void TofServer::UpdateHealthAndGauge() {
  metrics_->calibrations().Set(static_cast<double>(store_->version_count()));
  std::lock_guard<std::mutex> lock(health_mu_);
  if (!server_) return;
  grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService();
  if (health == nullptr) return;
  // Reconstruction goes on from the cached calibrations while the store
  // cannot take writes; only the calibration service reports it.
  health->SetServingStatus(!draining_);
  health->SetServingStatus(kReconstructionService, !draining_);
  health->SetServingStatus(kCalibrationService,
                           !draining_ && store_->writable());
}

TofServer::~TofServer() { Shutdown(std::chrono::seconds(0)); }

}  // namespace tof::server
