#pragma once
// A real tof-server process for multi-replica and memory tests: started
// with fork/exec on a free loopback port, waited for through
// grpc.health.v1, signalled and reaped. The binary is TOF_SERVER_BINARY (a
// compile definition) or one given by path.

#include <arpa/inet.h>
#include <grpcpp/grpcpp.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "grpc/health/v1/health.grpc.pb.h"

namespace tof::testing {

inline int FreeLoopbackPort() {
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

class ServerProcess final {
 public:
#ifdef TOF_SERVER_BINARY
  // TOF_SERVER_BINARY with `args` after --listen/--metrics-listen/
  // --log-level/--workers 1.
  explicit ServerProcess(std::vector<std::string> args)
      : ServerProcess(TOF_SERVER_BINARY, WithOneWorker(std::move(args))) {}
#endif
  // `binary` with `args` after --listen/--metrics-listen/--log-level.
  ServerProcess(std::string binary, std::vector<std::string> args)
      : binary_(std::move(binary)), args_(std::move(args)) {
    port_ = FreeLoopbackPort();
    Start();
  }
  ~ServerProcess() { Kill(SIGKILL); }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  int port() const { return port_; }
  std::string target() const { return "127.0.0.1:" + std::to_string(port_); }
  pid_t pid() const { return pid_; }

  // Starts it again (same port and arguments) after Kill.
  void Start() {
    std::vector<std::string> argv = {binary_,
                                     "--listen",
                                     target(),
                                     "--metrics-listen",
                                     "",
                                     "--log-level",
                                     "warn"};
    argv.insert(argv.end(), args_.begin(), args_.end());
    pid_ = ::fork();
    if (pid_ == 0) {
      std::vector<char*> c;
      for (std::string& a : argv) c.push_back(a.data());
      c.push_back(nullptr);
      ::execv(binary_.c_str(), c.data());
      ::_exit(127);
    }
  }

  // The grpc.health.v1 status of `service` ("" = the server), waiting up to
  // `timeout` for the server to listen. False when it cannot be asked.
  bool Serving(
      const std::string& service = "",
      std::chrono::milliseconds timeout = std::chrono::seconds(10)) const {
    grpc::ChannelArguments args;
    args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 50);
    args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 50);
    args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 200);
    auto channel = grpc::CreateCustomChannel(
        target(), grpc::InsecureChannelCredentials(), args);
    auto health = grpc::health::v1::Health::NewStub(channel);
    grpc::ClientContext context;
    context.set_wait_for_ready(true);
    context.set_deadline(std::chrono::system_clock::now() + timeout);
    grpc::health::v1::HealthCheckRequest request;
    request.set_service(service);
    grpc::health::v1::HealthCheckResponse response;
    return health->Check(&context, request, &response).ok() &&
           response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  }

  // True while the process runs; once it has exited (e.g. crashed) it is
  // reaped and exit_status() holds its wait status.
  bool Running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == 0) return true;
    exit_status_ = status;
    pid_ = -1;
    return false;
  }
  int exit_status() const { return exit_status_; }

  // Sends `signal`; for SIGKILL/SIGTERM also reaps the process. Returns its
  // wait status (or 0 when not reaped).
  int Kill(int signal) {
    if (pid_ <= 0) return 0;
    ::kill(pid_, signal);
    if (signal != SIGKILL && signal != SIGTERM) return 0;
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }

 private:
  static std::vector<std::string> WithOneWorker(std::vector<std::string> args) {
    args.insert(args.begin(), {"--workers", "1"});
    return args;
  }

  std::string binary_;
  std::vector<std::string> args_;
  int port_ = 0;
  pid_t pid_ = -1;
  int exit_status_ = 0;
};

}  // namespace tof::testing
