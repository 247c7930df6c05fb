// slow-streams-rss: the resident set (VmRSS) of a real tof-server against
// the number of slow streams (1024 x 1024 four-tap float32 frames, 16 MiB,
// whose results are never read). For each count it starts a fresh server
// (`--server`, with the flags after `--`), lets the streams write until
// the server stops taking frames, and prints one markdown table row: idle,
// peak and settled RSS, frames the server took, and whether it was still
// running. Used by scripts/memory-test.sh; any tof-server binary works, so
// builds of two commits can be compared with the same command.
//
//   slow-streams-rss --server build/server/tof-server --streams 1,2,4,8,64
//       -- --max-in-flight-bytes 268435456   (one command line)

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <string>
#include <vector>

#include "service/process_rss.h"
#include "service/server_process.h"
#include "service/slow_stream_load.h"
#include "service/test_dir.h"

int main(int argc, char** argv) {
  using namespace tof::testing;
  std::string binary;
  std::vector<int> counts = {1, 2, 4, 8, 64};
  double quiet_s = 3;
  double timeout_s = 90;
  std::vector<std::string> server_flags;
  CLI::App app{
      "RSS of a tof-server against the number of slow 1024x1024 streams",
      "slow-streams-rss"};
  app.add_option("--server", binary, "the tof-server binary")->required();
  app.add_option("--streams", counts, "stream counts, e.g. 1,2,4,8,64")
      ->delimiter(',');
  app.add_option("--quiet-s",
                 quiet_s,
                 "the server has stopped taking frames once no write completed "
                 "for this long");
  app.add_option(
      "--timeout-s", timeout_s, "give up waiting for that after this");
  app.footer("Arguments after -- go to tof-server.");
  app.allow_extras();  // the tof-server flags after --
  CLI11_PARSE(app, argc, argv);
  server_flags = app.remaining();
  if (!server_flags.empty() && server_flags.front() == "--") {
    server_flags.erase(server_flags.begin());
  }

  std::printf(
      "| slow streams | idle RSS MiB | peak RSS MiB | settled RSS MiB "
      "| frames written | server |\n|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  int failures = 0;
  for (const int streams : counts) {
    TempDir dir;
    std::vector<std::string> args = {"--calibration-store",
                                     "dir:" + dir.Sub("cal"),
                                     "--grace-period-s",
                                     "2"};
    args.insert(args.end(), server_flags.begin(), server_flags.end());
    ServerProcess server(binary, args);
    if (!server.Serving()) {
      std::fprintf(
          stderr, "slow-streams-rss: %s did not start\n", binary.c_str());
      return 1;
    }
    const std::int64_t idle = VmRssBytes(server.pid());
    RssSampler sampler(server.pid());
    std::int64_t settled = 0;
    std::int64_t taken = 0;
    bool stalled = false;
    {
      SlowStreamLoad load(server.target(), streams, 1024, 1024);
      stalled = load.WaitUntilStalled(
          std::chrono::milliseconds(static_cast<int>(quiet_s * 1000)),
          std::chrono::milliseconds(static_cast<int>(timeout_s * 1000)));
      settled = sampler.now_bytes();
      taken = load.frames_written();
    }
    const std::int64_t peak = sampler.peak_bytes();
    const bool running = server.Running();
    failures += !running;
    std::printf("| %d | %.0f | %.0f | %.0f | %lld%s | %s |\n",
                streams,
                Mebibytes(idle),
                Mebibytes(peak),
                Mebibytes(settled),
                static_cast<long long>(taken),
                stalled ? "" : " (still writing)",
                running ? "running" : "exited");
    std::fflush(stdout);
  }
  return failures == 0 ? 0 : 1;
}
