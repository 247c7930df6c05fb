// The real tof-server binary: --help documents every flag, a bad flag is a
// usage error, and SIGTERM shuts it down gracefully (exit status 0).

#include <arpa/inet.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

#include "grpc/health/v1/health.grpc.pb.h"
#include "service/test_dir.h"

namespace tof::testing {
namespace {

std::string RunAndCapture(const std::string& command, int* status) {
  std::string out;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return out;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), pipe)) > 0) out.append(buf, n);
  *status = ::pclose(pipe);
  return out;
}

int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  socklen_t len = sizeof(addr);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  ::close(fd);
  return ntohs(addr.sin_port);
}

TEST(ServerBinary, HelpDocumentsEveryFlag) {
  int status = -1;
  const std::string help =
      RunAndCapture(std::string(TOF_SERVER_BINARY) + " --help", &status);
  EXPECT_EQ(WEXITSTATUS(status), 0);
  for (const char* flag : {"--listen",
                           "--metrics-listen",
                           "--calibration-store",
                           "--calibration-store-file",
                           "TOF_CALIBRATION_STORE",
                           "--token-file",
                           "--allow-unauthenticated-writes",
                           "--tls-cert",
                           "--tls-key",
                           "--tls-client-ca",
                           "--workers",
                           "--max-in-flight",
                           "--max-message-bytes",
                           "--grace-period-s",
                           "--log-level",
                           "--log-format",
                           "--config",
                           "TOF_SERVER_TOKEN"}) {
    EXPECT_NE(help.find(flag), std::string::npos) << flag << "\n" << help;
  }
  const std::string bad = RunAndCapture(
      std::string(TOF_SERVER_BINARY) + " --max-in-flight 0", &status);
  EXPECT_NE(WEXITSTATUS(status), 0);
  EXPECT_NE(bad.find("max-in-flight"), std::string::npos) << bad;
}

TEST(ServerBinary, SigtermShutsDownGracefully) {
  TempDir dir;
  const int port = FreePort();
  const std::string listen = "127.0.0.1:" + std::to_string(port);
  const std::string cal_dir = dir.Sub("cal");
  const std::string cal = "dir:" + cal_dir;
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::execl(TOF_SERVER_BINARY,
            TOF_SERVER_BINARY,
            "--listen",
            listen.c_str(),
            "--metrics-listen",
            "",
            "--calibration-store",
            cal.c_str(),
            "--log-level",
            "warn",
            "--grace-period-s",
            "2",
            "--workers",
            "1",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Short reconnect backoff: the first attempts race the server's start.
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 50);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 50);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 200);
  auto channel = grpc::CreateCustomChannel(
      listen, grpc::InsecureChannelCredentials(), args);
  auto health = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext context;
  context.set_wait_for_ready(true);  // until the server listens
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(10));
  grpc::health::v1::HealthCheckResponse response;
  const bool serving =
      health->Check(&context, {}, &response).ok() &&
      response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  EXPECT_TRUE(serving);
  const auto signalled = std::chrono::steady_clock::now();
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  int status = 0;
  pid_t done = 0;
  // The grace period is 2 s; idle client connections may hold shutdown
  // until it ends (see server/README.md), so allow it plus margin.
  for (int i = 0; i < 200 && done == 0; ++i) {
    done = ::waitpid(pid, &status, WNOHANG);
    if (done == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (done == 0) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    FAIL() << "tof-server did not exit within 10 s of SIGTERM";
  }
  RecordProperty(
      "exit_ms",
      static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(
                           std::chrono::steady_clock::now() - signalled)
                           .count()));
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_TRUE(std::filesystem::is_directory(cal_dir));
}

}  // namespace
}  // namespace tof::testing
