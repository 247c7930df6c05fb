// tof-server: the gRPC reconstruction service. See server/README.md.

#include <pthread.h>
#include <spdlog/spdlog.h>

#include <csignal>
#include <cstdio>

#include "tof/server/logging.h"
#include "tof/server/options.h"
#include "tof/server/tof_server.h"
#include "tof/wire/resident_message_buffers.h"

int main(int argc, char** argv) {
  // Without it glibc hands each frame's multi-MiB request and response
  // buffers back to the kernel on free and the next frame faults every page
  // in again inside memcpy (docs/performance-log.md has the cost).
  tof::wire::KeepMessageBuffersResident();
  using tof::server::ParseOutcome;
  tof::server::ParsedOptions parsed =
      tof::server::ParseServerOptions(argc, argv, tof::server::ServerVersion());
  if (parsed.outcome == ParseOutcome::kExit) return parsed.exit_code;
  tof::server::ServerOptions& options = parsed.options;

  tof::Status logging =
      tof::server::SetupLogging(options.log_level, options.log_format);
  if (!logging.ok()) {
    std::fprintf(stderr, "tof-server: %s\n", logging.message().c_str());
    return 2;
  }
  for (tof::Status resolved :
       {tof::server::ResolveToken(&options),
        tof::server::ResolveCalibrationStore(&options)}) {
    if (!resolved.ok()) {
      spdlog::critical("{}", resolved.message());
      return 2;
    }
  }
  if (!options.config.empty())
    spdlog::info("configuration from {}", options.config);

  // Block the shutdown signals in every thread (the mask is inherited) and
  // wait for them synchronously below.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  std::unique_ptr<tof::server::TofServer> server;
  tof::Status started = tof::server::TofServer::Start(options, &server);
  if (!started.ok()) {
    spdlog::critical("cannot start: {}", started.message());
    return 1;
  }
  int received = 0;
  sigwait(&signals, &received);
  spdlog::info("received {}", received == SIGTERM ? "SIGTERM" : "SIGINT");
  server->Shutdown(std::chrono::duration<double>(options.grace_period_s));
  return 0;
}
