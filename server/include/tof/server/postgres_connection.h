#pragma once
// One libpq connection with bounded waits: every query runs through libpq's
// asynchronous API and gives up after its timeout (the connection is closed
// then, so a server that stopped answering cannot hold a thread), and every
// failure is a grpc::Status: UNAVAILABLE when the database cannot be reached
// or did not answer in time, ABORTED for a serialization failure or
// deadlock, INTERNAL otherwise. Messages start with the database's
// description and never contain its password.
//
// Not thread-safe: one owner at a time.

#include <grpcpp/support/status.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

struct pg_conn;
struct pg_result;

namespace tof::server {

// A parsed connection string (a postgresql:// URI or libpq key-value pairs)
// with this server's defaults for what it leaves unset: connect_timeout=3,
// TCP keepalives, tcp_user_timeout=10000, application_name=tof-server.
struct PostgresDsn {
  std::vector<std::string> keywords;
  std::vector<std::string> values;
  // "postgresql://user@host:port/dbname": what the logs and errors show.
  std::string description;
};

// INVALID_ARGUMENT with libpq's reason when `dsn` does not parse.
grpc::Status ParsePostgresDsn(const std::string& dsn, PostgresDsn* out);

// One query's rows; text or binary values as requested.
class PostgresResult final {
 public:
  PostgresResult() = default;
  explicit PostgresResult(pg_result* result);
  int rows() const;
  bool is_null(int row, int column) const;
  std::string value(int row, int column) const;
  // A binary-format int8 / int4 column.
  std::int64_t binary_int(int row, int column) const;

 private:
  std::shared_ptr<pg_result> result_;
};

// A query parameter: text, or binary (bytea) bytes.
struct PostgresParam {
  std::string value;
  bool binary = false;
};

struct PostgresNotification {
  std::string channel;
  std::string payload;
  int backend_pid = 0;
};

class PostgresConnection final {
 public:
  // Connects (bounded by the DSN's connect_timeout) and sets the server-side
  // statement_timeout to `timeout`.
  static grpc::Status Connect(const PostgresDsn& dsn,
                              std::chrono::milliseconds timeout,
                              std::unique_ptr<PostgresConnection>* out);
  ~PostgresConnection();
  PostgresConnection(const PostgresConnection&) = delete;
  PostgresConnection& operator=(const PostgresConnection&) = delete;

  // False once the connection broke or a query timed out.
  bool usable() const;
  // For an idle connection: reads whatever the server sent meanwhile (a
  // closed socket, a termination notice) without waiting, then usable().
  bool CheckIdle();
  // The socket to poll for notifications; -1 when not usable.
  int socket() const;
  int backend_pid() const;

  // Runs one statement with $1.. parameters; results in binary format when
  // `binary_results`. Waits at most the connection's timeout.
  grpc::Status Exec(const std::string& sql,
                    const std::vector<PostgresParam>& params = {},
                    PostgresResult* out = nullptr,
                    bool binary_results = false);
  // Reads what the socket holds and returns the notifications received.
  grpc::Status TakeNotifications(std::vector<PostgresNotification>* out);

 private:
  PostgresConnection(pg_conn* conn,
                     std::string description,
                     std::chrono::milliseconds timeout);
  grpc::Status Broken(const std::string& what);

  pg_conn* conn_;
  const std::string description_;
  const std::chrono::milliseconds timeout_;
  bool usable_ = true;
};

}  // namespace tof::server
