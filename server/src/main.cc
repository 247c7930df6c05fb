// tof-server: the gRPC reconstruction service. See server/README.md.

#include <malloc.h>
#include <pthread.h>

#include <csignal>
#include <cstdio>

#include <spdlog/spdlog.h>

#include "tof/server/logging.h"
#include "tof/server/options.h"
#include "tof/server/tof_server.h"

namespace {

// Every frame allocates its request's sample bytes (8 MiB for a 1024 x 1024
// uint16 four-tap frame) and its response maps (~2 MiB), and frees them when
// answered. glibc's defaults give such blocks back to the kernel on free
// (mmap, heap trimming), so the next frame faults every page in again: at
// 1024^2 that was ~16 ms of server CPU per frame (page faults and zeroing
// inside memcpy; docs/performance.md). Keeping up to 128 MiB of freed heap
// and serving blocks below 32 MiB (glibc's upper limit) from it reuses the
// same pages frame after frame.
void KeepFrameBuffersResident() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 128 << 20);
}

}  // namespace

int main(int argc, char** argv) {
  KeepFrameBuffersResident();
  using tof::server::ParseOutcome;
  tof::server::ParsedOptions parsed =
      tof::server::ParseServerOptions(argc, argv, tof::server::ServerVersion());
  if (parsed.outcome == ParseOutcome::kExit) return parsed.exit_code;
  tof::server::ServerOptions& options = parsed.options;

  tof::Status logging = tof::server::SetupLogging(options.log_level, options.log_format);
  if (!logging.ok()) {
    std::fprintf(stderr, "tof-server: %s\n", logging.message().c_str());
    return 2;
  }
  tof::Status token = tof::server::ResolveToken(&options);
  if (!token.ok()) {
    spdlog::critical("{}", token.message());
    return 2;
  }
  if (!options.config.empty()) spdlog::info("configuration from {}", options.config);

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
