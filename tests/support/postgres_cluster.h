#pragma once
// A throw-away PostgreSQL 15 cluster for tests: initdb into a temporary
// directory, pg_ctl start on a free loopback port, stopped and removed at
// scope exit. PostgreSQL refuses to run as root, so as root the server runs
// as the `postgres` system user that Debian's package creates (runuser).
// Trust authentication on 127.0.0.1 only: a test cluster, never a deployment.
//
//   PostgresCluster pg;                   // ASSERT_TRUE(pg.ok()) <<
//   pg.error(); pg.dsn()                              //
//   "postgresql://tof@127.0.0.1:PORT/tof" pg.Stop(/*immediate=*/true); // a
//   crash pg.Start();                           // the same data, the same port

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace tof::testing {

class PostgresCluster final {
 public:
  static constexpr const char* kBinDir = "/usr/lib/postgresql/15/bin";

  PostgresCluster() {
    char pattern[] = "/tmp/tof-pg-XXXXXX";
    if (::mkdtemp(pattern) == nullptr) {
      error_ = "mkdtemp failed";
      return;
    }
    dir_ = pattern;
    port_ = FreePort();
    if (!std::filesystem::exists(std::string(kBinDir) + "/initdb")) {
      error_ = std::string(kBinDir) +
               "/initdb not found: install Debian's postgresql package "
               "(scripts/setup.sh does)";
      return;
    }
    if (::geteuid() == 0) Run("chown postgres " + dir_);
    if (Run(AsServerUser(std::string(kBinDir) + "/initdb -D " + dir_ +
                         "/data -A trust -U tof --no-sync -E UTF8") +
            " > " + dir_ + "/initdb.log 2>&1") != 0) {
      error_ = "initdb failed: see " + dir_ + "/initdb.log";
      return;
    }
    if (!Start()) return;
    if (Psql("postgres", "CREATE DATABASE tof") != 0) {
      error_ = "CREATE DATABASE tof failed";
    }
  }
  ~PostgresCluster() {
    Stop(/*immediate=*/true);
    if (!dir_.empty() && std::getenv("TOF_KEEP_PG") == nullptr) {
      std::error_code ec;
      std::filesystem::remove_all(dir_, ec);
    }
  }
  PostgresCluster(const PostgresCluster&) = delete;
  PostgresCluster& operator=(const PostgresCluster&) = delete;

  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  int port() const { return port_; }
  const std::string& dir() const { return dir_; }
  std::string dsn() const {
    return "postgresql://tof@127.0.0.1:" + std::to_string(port_) + "/tof";
  }

  // Starts the server (waits until it accepts connections).
  bool Start() {
    const std::string cmd = AsServerUser(
        std::string(kBinDir) + "/pg_ctl -D " + dir_ + "/data -l " + dir_ +
        "/server.log -w -t 30 -o \"-p " + std::to_string(port_) + " -k " +
        dir_ + " -c listen_addresses=127.0.0.1 -c fsync=off\" start");
    if (Run(cmd + " > /dev/null") != 0) {
      error_ = "pg_ctl start failed: see " + dir_ + "/server.log";
      return false;
    }
    running_ = true;
    return true;
  }
  // immediate: the server dies without a checkpoint, as in a crash.
  void Stop(bool immediate) {
    if (!running_) return;
    Run(AsServerUser(std::string(kBinDir) + "/pg_ctl -D " + dir_ + "/data -m " +
                     (immediate ? "immediate" : "fast") + " -w stop") +
        " > /dev/null 2>&1");
    running_ = false;
  }

  // Runs SQL through psql; returns its exit status. Output to `out` if set.
  int Psql(const std::string& db,
           const std::string& sql,
           std::string* out = nullptr) const {
    const std::string cmd =
        "psql -X -q -t -A -v ON_ERROR_STOP=1 -h 127.0.0.1 -p " +
        std::to_string(port_) + " -U tof -d " + db + " -c \"" + sql + "\" 2>&1";
    FILE* pipe = ::popen(cmd.c_str(), "r");
    if (pipe == nullptr) return -1;
    std::string text;
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof(buf), pipe)) > 0) text.append(buf, n);
    const int status = ::pclose(pipe);
    while (!text.empty() && text.back() == '\n') text.pop_back();
    if (out) *out = text;
    return status;
  }

 private:
  static int FreePort() {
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
  static std::string AsServerUser(const std::string& cmd) {
    return ::geteuid() == 0 ? "runuser -u postgres -- " + cmd : cmd;
  }
  static int Run(const std::string& cmd) { return std::system(cmd.c_str()); }

  std::string dir_;
  std::string error_;
  int port_ = 0;
  bool running_ = false;
};

}  // namespace tof::testing
