#include "tof/server/postgres_connection.h"

#include <endian.h>
#include <libpq-fe.h>
#include <poll.h>
#include <spdlog/spdlog.h>

#include <cerrno>
#include <cstring>
#include <map>

namespace tof::server {
namespace {

using Clock = std::chrono::steady_clock;

// What this server sets unless the connection string does.
const std::pair<const char*, const char*> kDefaults[] = {
    {"connect_timeout", "3"},  // seconds per address tried
    {"keepalives", "1"},       // find a dead peer on an idle connection
    {"keepalives_idle", "10"},
    {"keepalives_interval", "3"},
    {"keepalives_count", "3"},
    {"tcp_user_timeout", "10000"},  // ms unacknowledged data may wait
    {"application_name", "tof-server"},
};

// libpq's multi-line messages as one line.
std::string Trimmed(const char* text) {
  std::string s;
  for (const char* p = text ? text : ""; *p != '\0'; ++p) {
    const bool space = *p == '\n' || *p == '\t' || *p == ' ';
    if (space && (s.empty() || s.back() == ' ')) continue;
    s += space ? ' ' : *p;
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

// SQLSTATE classes and codes that mean "try again later", not "wrong".
bool IsTransient(const std::string& sqlstate) {
  return sqlstate.rfind("08", 0) == 0 ||  // connection exception
         sqlstate.rfind("53", 0) == 0 ||  // insufficient resources
         sqlstate == "57P01" ||
         sqlstate == "57P02" ||  // admin / crash shutdown
         sqlstate == "57P03" ||  // cannot connect now
         sqlstate == "57014";    // statement timeout
}

}  // namespace

grpc::Status ParsePostgresDsn(const std::string& dsn, PostgresDsn* out) {
  char* error = nullptr;
  PQconninfoOption* options = PQconninfoParse(dsn.c_str(), &error);
  if (options == nullptr) {
    std::string reason = error ? Trimmed(error) : "out of memory";
    if (error) PQfreemem(error);
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        "not a PostgreSQL connection string: " + reason);
  }
  std::map<std::string, std::string> set;
  for (PQconninfoOption* o = options; o->keyword != nullptr; ++o) {
    if (o->val != nullptr && o->val[0] != '\0') set[o->keyword] = o->val;
  }
  PQconninfoFree(options);
  for (const auto& [key, value] : kDefaults) set.emplace(key, value);
  out->keywords.clear();
  out->values.clear();
  for (const auto& [key, value] : set) {
    out->keywords.push_back(key);
    out->values.push_back(value);
  }
  auto get = [&set](const char* key, const char* fallback) {
    auto it = set.find(key);
    return it == set.end() ? std::string(fallback) : it->second;
  };
  const std::string host = get("host", get("hostaddr", "localhost").c_str());
  const std::string user = get("user", "");
  out->description = "postgresql://" + (user.empty() ? "" : user + "@") + host +
                     ":" + get("port", "5432") + "/" +
                     get("dbname", user.empty() ? "postgres" : user.c_str());
  return grpc::Status::OK;
}

PostgresResult::PostgresResult(pg_result* result)
    : result_(result, [](pg_result* r) { PQclear(r); }) {}

int PostgresResult::rows() const {
  return result_ ? PQntuples(result_.get()) : 0;
}

bool PostgresResult::is_null(int row, int column) const {
  return PQgetisnull(result_.get(), row, column) != 0;
}

std::string PostgresResult::value(int row, int column) const {
  return std::string(
      PQgetvalue(result_.get(), row, column),
      static_cast<std::size_t>(PQgetlength(result_.get(), row, column)));
}

std::int64_t PostgresResult::binary_int(int row, int column) const {
  const char* p = PQgetvalue(result_.get(), row, column);
  const int n = PQgetlength(result_.get(), row, column);
  if (n == 8) {
    std::uint64_t v;
    std::memcpy(&v, p, 8);
    return static_cast<std::int64_t>(be64toh(v));
  }
  if (n == 4) {
    std::uint32_t v;
    std::memcpy(&v, p, 4);
    return static_cast<std::int32_t>(be32toh(v));
  }
  return 0;
}

PostgresConnection::PostgresConnection(pg_conn* conn,
                                       std::string description,
                                       std::chrono::milliseconds timeout)
    : conn_(conn), description_(std::move(description)), timeout_(timeout) {}

PostgresConnection::~PostgresConnection() { PQfinish(conn_); }

grpc::Status PostgresConnection::Connect(
    const PostgresDsn& dsn,
    std::chrono::milliseconds timeout,
    std::unique_ptr<PostgresConnection>* out) {
  std::vector<const char*> keywords;
  std::vector<const char*> values;
  for (std::size_t i = 0; i < dsn.keywords.size(); ++i) {
    keywords.push_back(dsn.keywords[i].c_str());
    values.push_back(dsn.values[i].c_str());
  }
  keywords.push_back(nullptr);
  values.push_back(nullptr);
  pg_conn* conn = PQconnectdbParams(keywords.data(), values.data(), 0);
  if (conn == nullptr || PQstatus(conn) != CONNECTION_OK) {
    const std::string reason =
        conn ? Trimmed(PQerrorMessage(conn)) : "out of memory";
    PQfinish(conn);
    return grpc::Status(grpc::StatusCode::UNAVAILABLE,
                        dsn.description + ": cannot connect: " + reason);
  }
  std::unique_ptr<PostgresConnection> c(
      new PostgresConnection(conn, dsn.description, timeout));
  // Server notices ("relation already exists, skipping", "terminating
  // connection") go to the log, not to stderr.
  PQsetNoticeProcessor(
      conn,
      [](void*, const char* message) {
        spdlog::debug("postgresql: {}", Trimmed(message));
      },
      nullptr);
  if (PQsetnonblocking(conn, 1) != 0)
    return c->Broken("cannot go non-blocking");
  grpc::Status set =
      c->Exec("SELECT set_config('statement_timeout', $1, false)",
              {{std::to_string(timeout.count())}});
  if (!set.ok()) return set;
  *out = std::move(c);
  return grpc::Status::OK;
}

bool PostgresConnection::usable() const {
  return usable_ && PQstatus(conn_) == CONNECTION_OK;
}

bool PostgresConnection::CheckIdle() {
  if (!usable()) return false;
  pollfd pfd{PQsocket(conn_), POLLIN, 0};
  if (::poll(&pfd, 1, 0) > 0 && !PQconsumeInput(conn_)) usable_ = false;
  return usable();
}

int PostgresConnection::socket() const {
  return usable() ? PQsocket(conn_) : -1;
}

int PostgresConnection::backend_pid() const { return PQbackendPID(conn_); }

grpc::Status PostgresConnection::Broken(const std::string& what) {
  usable_ = false;
  return grpc::Status(
      grpc::StatusCode::UNAVAILABLE,
      description_ + ": " + what + ": " + Trimmed(PQerrorMessage(conn_)));
}

grpc::Status PostgresConnection::Exec(const std::string& sql,
                                      const std::vector<PostgresParam>& params,
                                      PostgresResult* out,
                                      bool binary_results) {
  if (!usable()) {
    return grpc::Status(grpc::StatusCode::UNAVAILABLE,
                        description_ + ": connection lost");
  }
  std::vector<const char*> values;
  std::vector<int> lengths;
  std::vector<int> formats;
  for (const PostgresParam& p : params) {
    values.push_back(p.value.data());
    lengths.push_back(static_cast<int>(p.value.size()));
    formats.push_back(p.binary ? 1 : 0);
  }
  if (!PQsendQueryParams(conn_,
                         sql.c_str(),
                         static_cast<int>(params.size()),
                         nullptr,
                         values.data(),
                         lengths.data(),
                         formats.data(),
                         binary_results ? 1 : 0)) {
    return Broken("cannot send query");
  }
  const Clock::time_point deadline = Clock::now() + timeout_;
  // Waits until the socket is ready for `events` or the deadline passes.
  auto wait = [&](short events) -> grpc::Status {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - Clock::now());
    if (left.count() <= 0) {
      usable_ = false;  // the query may still run: this connection is done
      return grpc::Status(grpc::StatusCode::UNAVAILABLE,
                          description_ + ": no answer within " +
                              std::to_string(timeout_.count()) + " ms");
    }
    pollfd pfd{PQsocket(conn_), events, 0};
    const int n = ::poll(&pfd, 1, static_cast<int>(left.count()));
    if (n < 0 && errno != EINTR) return Broken("poll failed");
    return grpc::Status::OK;
  };
  for (;;) {  // send everything (a large bytea parameter takes several writes)
    const int flushed = PQflush(conn_);
    if (flushed == 0) break;
    if (flushed < 0) return Broken("cannot send query");
    grpc::Status s = wait(POLLOUT | POLLIN);
    if (!s.ok()) return s;
    if (!PQconsumeInput(conn_)) return Broken("connection lost");
  }
  grpc::Status result = grpc::Status::OK;
  bool have_result = false;
  for (;;) {
    while (PQisBusy(conn_)) {
      grpc::Status s = wait(POLLIN);
      if (!s.ok()) return s;
      if (!PQconsumeInput(conn_)) return Broken("connection lost");
    }
    pg_result* r = PQgetResult(conn_);
    if (r == nullptr) break;
    PostgresResult holder(r);
    const ExecStatusType status = PQresultStatus(r);
    if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) {
      if (out && !have_result) *out = holder;
      have_result = true;
      continue;
    }
    if (!result.ok()) continue;  // keep the first error
    const char* state = PQresultErrorField(r, PG_DIAG_SQLSTATE);
    const std::string sqlstate = state ? state : "";
    const std::string message =
        description_ + ": " + Trimmed(PQresultErrorMessage(r)) +
        (sqlstate.empty() ? "" : " (SQLSTATE " + sqlstate + ")");
    grpc::StatusCode code = grpc::StatusCode::INTERNAL;
    if (sqlstate == "40001" || sqlstate == "40P01") {
      code = grpc::StatusCode::ABORTED;
    } else if (IsTransient(sqlstate) || PQstatus(conn_) != CONNECTION_OK) {
      code = grpc::StatusCode::UNAVAILABLE;
    }
    result = grpc::Status(code, message);
  }
  if (PQstatus(conn_) != CONNECTION_OK) usable_ = false;
  return result;
}

grpc::Status PostgresConnection::TakeNotifications(
    std::vector<PostgresNotification>* out) {
  if (!usable()) {
    return grpc::Status(grpc::StatusCode::UNAVAILABLE,
                        description_ + ": connection lost");
  }
  if (!PQconsumeInput(conn_)) return Broken("connection lost");
  while (PGnotify* n = PQnotifies(conn_)) {
    out->push_back(
        {n->relname ? n->relname : "", n->extra ? n->extra : "", n->be_pid});
    PQfreemem(n);
  }
  return grpc::Status::OK;
}

}  // namespace tof::server
