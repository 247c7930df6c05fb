// Command-line flags, the JSON config file, token resolution, logging and
// the metrics endpoint.

#include "tof/server/options.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <vector>

#include "service/server_fixture.h"
#include "tof/fast_polish.h"
#include "tof/server/logging.h"

namespace tof::server {
namespace {

using tof::testing::TempDir;

ParsedOptions Parse(std::vector<const char*> args) {
  args.insert(args.begin(), "tof-server");
  return ParseServerOptions(
      static_cast<int>(args.size()), args.data(), "1.2.3");
}

TEST(ServerOptions, DefaultsAreTheDocumentedOnes) {
  const ParsedOptions p = Parse({});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun);
  const ServerOptions& o = p.options;
  EXPECT_EQ(o.listen, "127.0.0.1:50051");
  EXPECT_EQ(o.metrics_listen, "127.0.0.1:9464");
  EXPECT_EQ(o.calibration_store, "");  // ResolveCalibrationStore decides
  EXPECT_EQ(o.calibration_store_file, "");
  EXPECT_EQ(o.workers, 0u);
  EXPECT_EQ(o.max_in_flight, 8u);
  EXPECT_EQ(o.inline_frame_subpixels, kInlineFrameSubpixelsAuto);
  EXPECT_EQ(o.max_message_bytes, 64u * kMebibyte);
  EXPECT_EQ(o.max_cadzow_pixel_iterations, 65536u * 15u);
  EXPECT_EQ(o.grace_period_s, 10.0);
  EXPECT_EQ(o.log_level, "info");
  EXPECT_EQ(o.log_format, "text");
  EXPECT_FALSE(o.allow_unauthenticated_writes);
}

TEST(ServerOptions, FlagsAreParsed) {
  const ParsedOptions p = Parse({"--listen",
                                 "0.0.0.0:6000",
                                 "--metrics-listen",
                                 "",
                                 "--calibration-store",
                                 "dir:/x",
                                 "--token-file",
                                 "/t",
                                 "--allow-unauthenticated-writes",
                                 "--tls-cert",
                                 "c",
                                 "--tls-key",
                                 "k",
                                 "--tls-client-ca",
                                 "ca",
                                 "--workers",
                                 "3",
                                 "--max-in-flight",
                                 "2",
                                 "--inline-frame-subpixels",
                                 "0",
                                 "--max-message-bytes",
                                 "1048576",
                                 "--grace-period-s",
                                 "2.5",
                                 "--log-level",
                                 "debug",
                                 "--log-format",
                                 "json"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun);
  const ServerOptions& o = p.options;
  EXPECT_EQ(o.listen, "0.0.0.0:6000");
  EXPECT_EQ(o.metrics_listen, "");
  EXPECT_EQ(o.calibration_store, "dir:/x");
  EXPECT_EQ(o.token_file, "/t");
  EXPECT_TRUE(o.allow_unauthenticated_writes);
  EXPECT_EQ(o.tls_cert, "c");
  EXPECT_EQ(o.tls_key, "k");
  EXPECT_EQ(o.tls_client_ca, "ca");
  EXPECT_EQ(o.workers, 3u);
  EXPECT_EQ(o.max_in_flight, 2u);
  EXPECT_EQ(o.inline_frame_subpixels, 0u);
  EXPECT_EQ(o.max_message_bytes, 1048576u);
  EXPECT_EQ(o.grace_period_s, 2.5);
  EXPECT_EQ(o.log_level, "debug");
  EXPECT_EQ(o.log_format, "json");
}

// Auto: small frames on gRPC's callback threads only where those (at least
// two) cover every worker; an explicit value always wins.
TEST(ServerOptions, InlineFrameThresholdFollowsThePoolSize) {
  ServerOptions o;
  ASSERT_EQ(o.inline_frame_subpixels, kInlineFrameSubpixelsAuto);
  EXPECT_EQ(InlineFrameSubpixels(o, 1), kDefaultInlineFrameSubpixels);
  EXPECT_EQ(InlineFrameSubpixels(o, 2), kDefaultInlineFrameSubpixels);
  EXPECT_EQ(InlineFrameSubpixels(o, 3), 0u);
  EXPECT_EQ(InlineFrameSubpixels(o, 16), 0u);
  o.inline_frame_subpixels = 0;
  EXPECT_EQ(InlineFrameSubpixels(o, 2), 0u);
  o.inline_frame_subpixels = 1000;
  EXPECT_EQ(InlineFrameSubpixels(o, 16), 1000u);
}

TEST(ServerOptions, BadValuesAreUsageErrors) {
  for (std::vector<const char*> args :
       {std::vector<const char*>{"--log-level", "loud"},
        {"--log-format", "xml"},
        {"--max-in-flight", "0"},
        {"--max-message-bytes", "12"},
        {"--workers", "many"},
        {"--inline-frame-subpixels", "-2"},
        {"--no-such-flag"}}) {
    const ParsedOptions p = Parse(args);
    EXPECT_EQ(p.outcome, ParseOutcome::kExit) << args[0];
    EXPECT_NE(p.exit_code, 0) << args[0];
  }
  const ParsedOptions help = Parse({"--help"});
  EXPECT_EQ(help.outcome, ParseOutcome::kExit);
  EXPECT_EQ(help.exit_code, 0);
}

TEST(ServerOptions, JsonConfigFileWithFlagOverrides) {
  TempDir dir;
  const std::string path = dir.Sub("server.json");
  std::ofstream(path) << R"({
    "listen": "0.0.0.0:7000",
    "max-in-flight": 5,
    "max_message_bytes": 2097152,
    "allow-unauthenticated-writes": true,
    "log-format": "json",
    "grace-period-s": 0.5
  })";
  const ParsedOptions p =
      Parse({"--config", path.c_str(), "--max-in-flight", "7"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun);
  EXPECT_EQ(p.options.listen, "0.0.0.0:7000");
  EXPECT_EQ(p.options.max_in_flight, 7u);  // the flag wins
  EXPECT_EQ(p.options.max_message_bytes, 2097152u);
  EXPECT_TRUE(p.options.allow_unauthenticated_writes);
  EXPECT_EQ(p.options.log_format, "json");
  EXPECT_EQ(p.options.grace_period_s, 0.5);
  EXPECT_EQ(p.options.config, path);

  std::ofstream(dir.Sub("typo.json")) << R"({"max-in-flite": 5})";
  const std::string typo = dir.Sub("typo.json");
  EXPECT_EQ(Parse({"--config", typo.c_str()}).outcome, ParseOutcome::kExit);
  std::ofstream(dir.Sub("broken.json")) << R"({"listen": )";
  const std::string broken = dir.Sub("broken.json");
  EXPECT_EQ(Parse({"--config", broken.c_str()}).outcome, ParseOutcome::kExit);
  std::ofstream(dir.Sub("bad.json")) << R"({"log-level": "loud"})";
  const std::string bad = dir.Sub("bad.json");
  EXPECT_EQ(Parse({"--config", bad.c_str()}).outcome, ParseOutcome::kExit);
  const std::string missing = dir.Sub("missing.json");
  EXPECT_EQ(Parse({"--config", missing.c_str()}).outcome, ParseOutcome::kExit);
}

TEST(ServerOptions, TokenFromFileOrEnvironment) {
  TempDir dir;
  ServerOptions o;
  o.token_file = dir.Sub("token");
  std::ofstream(o.token_file) << "  abc123\n";
  ASSERT_TRUE(ResolveToken(&o).ok());
  EXPECT_EQ(o.token, "abc123");
  std::ofstream(o.token_file) << "\n";
  EXPECT_FALSE(ResolveToken(&o).ok());
  o.token_file = dir.Sub("absent");
  Status s = ResolveToken(&o);
  EXPECT_NE(s.message().find("--token-file"), std::string::npos);

  ServerOptions env;
  ::setenv("TOF_SERVER_TOKEN", "from-env", 1);
  ASSERT_TRUE(ResolveToken(&env).ok());
  EXPECT_EQ(env.token, "from-env");
  ::unsetenv("TOF_SERVER_TOKEN");
  ServerOptions none;
  ASSERT_TRUE(ResolveToken(&none).ok());
  EXPECT_TRUE(none.token.empty());
}

TEST(Logging, LevelsAndFormats) {
  EXPECT_TRUE(SetupLogging("debug", "json").ok());
  EXPECT_TRUE(SetupLogging("warn", "text").ok());
  EXPECT_FALSE(SetupLogging("loud", "text").ok());
  EXPECT_FALSE(SetupLogging("info", "xml").ok());
  EXPECT_TRUE(SetupLogging("info", "text").ok());
}

// GET http://127.0.0.1:<port>/metrics with a plain socket.
std::string HttpGetMetrics(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    ::close(fd);
    return "";
  }
  const std::string request =
      "GET /metrics HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n";
  (void)::write(fd, request.data(), request.size());
  std::string response;
  char buf[4096];
  ssize_t n;
  while ((n = ::read(fd, buf, sizeof(buf))) > 0) response.append(buf, n);
  ::close(fd);
  return response;
}

TEST(ServerOptions, CalibrationStoreFromFileFlagEnvironmentOrDefault) {
  TempDir dir;
  ServerOptions file;
  file.calibration_store_file = dir.Sub("dsn");
  std::ofstream(file.calibration_store_file)
      << "  postgresql://tof@db:5432/tof\n";
  ASSERT_TRUE(ResolveCalibrationStore(&file).ok());
  EXPECT_EQ(file.calibration_store, "postgresql://tof@db:5432/tof");
  std::ofstream(file.calibration_store_file) << "\n";
  Status empty = ResolveCalibrationStore(&file);
  EXPECT_NE(empty.message().find("is empty"), std::string::npos)
      << empty.message();
  file.calibration_store_file = dir.Sub("absent");
  Status absent = ResolveCalibrationStore(&file);
  EXPECT_NE(absent.message().find("--calibration-store-file"),
            std::string::npos);

  ::setenv("TOF_CALIBRATION_STORE", "dir:/from-env", 1);
  ServerOptions flag;
  flag.calibration_store = "dir:/from-flag";
  ASSERT_TRUE(ResolveCalibrationStore(&flag).ok());
  EXPECT_EQ(flag.calibration_store, "dir:/from-flag");
  ServerOptions env;
  ASSERT_TRUE(ResolveCalibrationStore(&env).ok());
  EXPECT_EQ(env.calibration_store, "dir:/from-env");
  ::unsetenv("TOF_CALIBRATION_STORE");
  ServerOptions none;
  ASSERT_TRUE(ResolveCalibrationStore(&none).ok());
  EXPECT_EQ(none.calibration_store, "dir:./calibrations");

  // The flag and the file are one setting: both is a usage error.
  EXPECT_EQ(
      Parse({"--calibration-store", "dir:/a", "--calibration-store-file", "/b"})
          .outcome,
      ParseOutcome::kExit);
}

TEST(Metrics, EndpointServesEveryFamily) {
  TempDir dir;
  ServerOptions o = tof::testing::TestOptions(dir);
  o.metrics_listen = "127.0.0.1:0";
  auto server = tof::testing::StartServer(o);
  ASSERT_NE(server, nullptr);
  ASSERT_GT(server->metrics_port(), 0);

  auto stub =
      v1::Reconstruction::NewStub(tof::testing::Connect(server->port()));
  v1::ReconstructFrameRequest request;
  *request.mutable_config() = tof::testing::MakeConfig(8, 8);
  *request.mutable_frame() = tof::testing::MakeFrame(1, 8, 8);
  for (int i = 0; i < 3; ++i) {
    grpc::ClientContext context;
    v1::DepthResult r;
    ASSERT_TRUE(stub->ReconstructFrame(&context, request, &r).ok());
  }
  request.mutable_config()->set_max_paths(0);
  grpc::ClientContext context;
  v1::DepthResult r;
  EXPECT_FALSE(stub->ReconstructFrame(&context, request, &r).ok());

  const std::string text = HttpGetMetrics(server->metrics_port());
  for (const std::string& expected : std::vector<std::string>{
           "tof_frames_total{status=\"ok\"} 3",
           "tof_frames_total{status=\"error\"} 0",
           "tof_macropixels_total{status=\"ok\"} 12",
           "tof_stage_duration_seconds_bucket{stage=\"decode\",le=\"1e-05\"}",
           "tof_stage_duration_seconds_count{stage=\"estimate\"} 3",
           "tof_stage_duration_seconds_count{stage=\"total\"} 3",
           "tof_stage_duration_seconds_bucket{stage=\"refine\",le=\"10\"}",
           "tof_queue_wait_seconds_count 3",
           "tof_active_streams 0",
           "tof_frames_in_flight 0",
           "tof_calibrations 0",
           "tof_calibration_store_up 1",
           "tof_calibration_store_write_seconds_count 0",
           "tof_calibration_store_notify_lag_seconds_count 0",
           "tof_build_info{kernels=\"" + std::string(PolishBatchKernelIsa()) +
               "\",version=\"",
           "tof_rpc_errors_total{code=\"INVALID_ARGUMENT\",method="
           "\"ReconstructFrame\"} 1",
       }) {
    EXPECT_NE(text.find(expected), std::string::npos)
        << "missing: " << expected << "\n"
        << text.substr(0, 3000);
  }
}

}  // namespace
}  // namespace tof::server
