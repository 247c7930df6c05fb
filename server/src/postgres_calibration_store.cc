#include "tof/server/postgres_calibration_store.h"

#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <random>
#include <sstream>

#include "tof/wire/array_codec.h"

namespace tof::server {
namespace {

using Clock = std::chrono::steady_clock;

constexpr char kChannel[] = "tof_calibrations";
// pg_advisory_xact_lock key that serialises migrations across replicas.
constexpr char kMigrationLockKey[] = "7301190001";

struct Migration {
  int version;
  const char* description;
  std::vector<const char*> statements;  // one SQL statement each
};

// Append-only: a migration, once released, is never edited.
const std::vector<Migration>& Migrations() {
  static const std::vector<Migration> kMigrations = {
      {1,
       "calibration counters and versions",
       {"CREATE TABLE calibration_counters ("
        "  id text PRIMARY KEY,"
        "  last_version bigint NOT NULL CHECK (last_version > 0))",
        "CREATE TABLE calibrations ("
        "  id text NOT NULL REFERENCES calibration_counters (id),"
        "  version bigint NOT NULL CHECK (version > 0),"
        "  sensor_id text NOT NULL,"
        "  create_time_ns bigint NOT NULL,"
        "  has_irf_gains boolean NOT NULL,"
        "  has_compensation boolean NOT NULL,"
        "  has_pdf_compensation boolean NOT NULL,"
        "  body bytea NOT NULL,"
        "  PRIMARY KEY (id, version))"}},
  };
  return kMigrations;
}

std::string Text(std::int64_t v) { return std::to_string(v); }
std::string Bool(bool b) { return b ? "true" : "false"; }

}  // namespace

grpc::Status MigratePostgresSchema(PostgresConnection& conn) {
  grpc::Status s = conn.Exec("BEGIN");
  if (!s.ok()) return s;
  auto fail = [&conn](grpc::Status status) {
    conn.Exec("ROLLBACK");
    return status;
  };
  for (const std::string& sql :
       {std::string("SELECT pg_advisory_xact_lock(") + kMigrationLockKey + ")",
        std::string("CREATE TABLE IF NOT EXISTS tof_schema_migrations ("
                    "  version integer PRIMARY KEY,"
                    "  description text NOT NULL,"
                    "  applied_at timestamptz NOT NULL DEFAULT now())")}) {
    s = conn.Exec(sql);
    if (!s.ok()) return fail(s);
  }
  PostgresResult applied;
  s = conn.Exec("SELECT coalesce(max(version), 0) FROM tof_schema_migrations",
                {},
                &applied);
  if (!s.ok()) return fail(s);
  const int current = std::stoi(applied.value(0, 0));
  const int known = Migrations().back().version;
  if (current > known) {
    spdlog::warn(
        "calibration store: schema version {} is newer than this "
        "server's {}; using it as is",
        current,
        known);
  }
  for (const Migration& m : Migrations()) {
    if (m.version <= current) continue;
    for (const char* sql : m.statements) {
      s = conn.Exec(sql);
      if (!s.ok()) return fail(s);
    }
    s = conn.Exec(
        "INSERT INTO tof_schema_migrations (version, description) VALUES ($1, "
        "$2)",
        {{Text(m.version)}, {m.description}});
    if (!s.ok()) return fail(s);
    spdlog::info("calibration store: applied schema migration {} ({})",
                 m.version,
                 m.description);
  }
  return conn.Exec("COMMIT");
}

PostgresCalibrationStore::PostgresCalibrationStore(PostgresDsn dsn,
                                                   Options options)
    : dsn_(std::move(dsn)), options_(std::move(options)) {}

grpc::Status PostgresCalibrationStore::Open(
    const std::string& dsn,
    const Options& options,
    std::unique_ptr<PostgresCalibrationStore>* out) {
  PostgresDsn parsed;
  grpc::Status s = ParsePostgresDsn(dsn, &parsed);
  if (!s.ok()) return s;
  std::unique_ptr<PostgresCalibrationStore> store(
      new PostgresCalibrationStore(std::move(parsed), options));
  store->wake_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (store->wake_fd_ < 0) {
    return grpc::Status(grpc::StatusCode::INTERNAL,
                        "calibration store: eventfd failed");
  }
  if (options.metrics.up) options.metrics.up->Set(0);
  grpc::Status first = store->ConnectListener();
  if (!first.ok()) {
    spdlog::warn(
        "calibration store {}: {}; starting without calibrations, "
        "writes refused until it is reachable",
        store->description(),
        first.error_message());
    store->SetUp(false, first.error_message());
  }
  store->listener_thread_ = std::thread([s = store.get()] { s->ListenLoop(); });
  *out = std::move(store);
  return grpc::Status::OK;
}

PostgresCalibrationStore::~PostgresCalibrationStore() {
  {
    std::lock_guard<std::mutex> lock(state_mu_);
    stop_ = true;
  }
  state_cv_.notify_all();
  const std::uint64_t one = 1;
  if (wake_fd_ >= 0) {
    [[maybe_unused]] ssize_t n = ::write(wake_fd_, &one, sizeof(one));
  }
  if (listener_thread_.joinable()) listener_thread_.join();
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

void PostgresCalibrationStore::SetUp(bool up, const std::string& reason) {
  bool changed = false;
  {
    std::lock_guard<std::mutex> lock(state_mu_);
    down_reason_ = up ? "" : reason;
    changed = up_.exchange(up) != up;
  }
  state_cv_.notify_all();
  if (options_.metrics.up) options_.metrics.up->Set(up ? 1 : 0);
  if (changed) {
    if (up) {
      spdlog::info("calibration store {}: connected; writes accepted",
                   description());
    } else {
      spdlog::error(
          "calibration store {}: unavailable ({}); serving the "
          "cached calibrations, writes refused",
          description(),
          reason);
    }
    NotifyObserver();
  }
}

bool PostgresCalibrationStore::WaitWritable(
    std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(state_mu_);
  return state_cv_.wait_for(lock, timeout, [this] {
    return up_.load() || stop_;
  }) && up_.load();
}

grpc::Status PostgresCalibrationStore::Unavailable(
    const std::string& why) const {
  return grpc::Status(
      grpc::StatusCode::UNAVAILABLE,
      "calibration store " + description() + " cannot take writes now: " + why);
}

grpc::Status PostgresCalibrationStore::ConnectListener() {
  listener_.reset();
  std::unique_ptr<PostgresConnection> conn;
  grpc::Status s =
      PostgresConnection::Connect(dsn_, options_.query_timeout, &conn);
  if (!s.ok()) return s;
  s = MigratePostgresSchema(*conn);
  if (!s.ok()) return s;
  // LISTEN before the read: a write committed during it is both in the read
  // and notified, never in neither.
  s = conn->Exec(std::string("LISTEN ") + kChannel);
  if (!s.ok()) return s;
  s = LoadAll(*conn);
  if (!s.ok()) return s;
  listener_ = std::move(conn);
  SetUp(true, "");
  return grpc::Status::OK;
}

grpc::Status PostgresCalibrationStore::LoadAll(PostgresConnection& conn) {
  PostgresResult rows;
  grpc::Status s = conn.Exec(
      "SELECT id, version, body FROM calibrations ORDER BY id, version",
      {},
      &rows,
      /*binary_results=*/true);
  if (!s.ok()) return s;
  std::map<std::string, Versions> all;
  int skipped = 0;
  for (int r = 0; r < rows.rows(); ++r) {
    const std::string id = rows.value(r, 0);
    const auto version = static_cast<std::uint32_t>(rows.binary_int(r, 1));
    Entry entry;
    if (!SnapshotFind(id, version, &entry)) {  // rows are never rewritten
      grpc::Status decoded =
          DecodeStoredCalibration(rows.value(r, 2), id, version, &entry);
      if (!decoded.ok()) {
        spdlog::error("calibration store {}: skipping {} v{}: {}",
                      description(),
                      id,
                      version,
                      decoded.error_message());
        ++skipped;
        continue;
      }
    }
    all[id][version] = std::move(entry);
  }
  const bool changed = SnapshotReplaceAll(std::move(all));
  spdlog::info("calibration store {}: loaded {} versions, skipped {}",
               description(),
               rows.rows() - skipped,
               skipped);
  if (changed) NotifyObserver();
  return grpc::Status::OK;
}

void PostgresCalibrationStore::Apply(const PostgresNotification& n) {
  std::istringstream in(n.payload);
  std::string op, id;
  std::int64_t sent_ns = 0;
  std::uint32_t version = 0;
  if (!(in >> op >> sent_ns >> id >> version) || version == 0) {
    spdlog::warn("calibration store {}: ignoring notification \"{}\"",
                 description(),
                 n.payload);
    return;
  }
  bool changed = false;
  if (op == "delete") {
    changed = SnapshotFind(id, version, nullptr);
    SnapshotErase(id, version);
  } else if (op == "put" && !SnapshotFind(id, version, nullptr)) {
    PostgresResult row;
    grpc::Status s = listener_->Exec(
        "SELECT body FROM calibrations WHERE id = $1 AND version = $2",
        {{id}, {Text(version)}},
        &row,
        /*binary_results=*/true);
    if (!s.ok()) {
      spdlog::warn("calibration store {}: cannot read {} v{}: {}",
                   description(),
                   id,
                   version,
                   s.error_message());
      return;  // a lost connection is found by the loop; the reload catches up
    }
    if (row.rows() == 0) return;  // deleted again already
    Entry entry;
    s = DecodeStoredCalibration(row.value(0, 0), id, version, &entry);
    if (!s.ok()) {
      spdlog::error("calibration store {}: skipping {} v{}: {}",
                    description(),
                    id,
                    version,
                    s.error_message());
      return;
    }
    SnapshotPut(std::move(entry));
    changed = true;
  }
  if (changed && options_.metrics.notify_lag_seconds) {
    options_.metrics.notify_lag_seconds->Observe(std::max<double>(
        0.0, static_cast<double>(NowUnixNs() - sent_ns) * 1e-9));
  }
  if (changed) NotifyObserver();
}

void PostgresCalibrationStore::ListenLoop() {
  std::mt19937_64 rng(std::random_device{}());
  std::chrono::milliseconds backoff = options_.reconnect_min;
  Clock::time_point last_traffic = Clock::now();
  auto stopping = [this] {
    std::lock_guard<std::mutex> lock(state_mu_);
    return stop_;
  };
  while (!stopping()) {
    if (!listener_ || !listener_->usable()) {
      grpc::Status s = ConnectListener();
      if (!s.ok()) {
        SetUp(false, s.error_message());
        // Jittered: replicas that lost the database together do not all
        // knock at the same instant.
        std::uniform_int_distribution<long> jitter(backoff.count() / 2,
                                                   backoff.count());
        pollfd wake{wake_fd_, POLLIN, 0};
        ::poll(&wake, 1, static_cast<int>(jitter(rng)));
        backoff = std::min(backoff * 2, options_.reconnect_max);
        continue;
      }
      backoff = options_.reconnect_min;
      last_traffic = Clock::now();
    }
    pollfd fds[2] = {{listener_->socket(), POLLIN, 0}, {wake_fd_, POLLIN, 0}};
    const int n =
        ::poll(fds, 2, static_cast<int>(options_.ping_interval.count()));
    if (fds[1].revents & POLLIN) break;
    grpc::Status s = grpc::Status::OK;
    if (n > 0) {
      std::vector<PostgresNotification> notes;
      s = listener_->TakeNotifications(&notes);
      for (const PostgresNotification& note : notes) Apply(note);
      last_traffic = Clock::now();
    } else if (Clock::now() - last_traffic >= options_.ping_interval) {
      s = listener_->Exec("SELECT 1");
      // A notification may have arrived with the answer.
      std::vector<PostgresNotification> notes;
      if (s.ok()) s = listener_->TakeNotifications(&notes);
      for (const PostgresNotification& note : notes) Apply(note);
      last_traffic = Clock::now();
    }
    if (!s.ok() || !listener_->usable()) {
      SetUp(false, s.ok() ? "connection lost" : s.error_message());
      listener_.reset();
    }
  }
}

grpc::Status PostgresCalibrationStore::Writer(PostgresConnection** out) {
  if (!up_.load()) {
    std::lock_guard<std::mutex> lock(state_mu_);
    return Unavailable(down_reason_.empty() ? "not connected" : down_reason_);
  }
  if (!writer_ || !writer_->CheckIdle()) {
    writer_.reset();
    grpc::Status s =
        PostgresConnection::Connect(dsn_, options_.query_timeout, &writer_);
    if (!s.ok()) return Unavailable(s.error_message());
  }
  *out = writer_.get();
  return grpc::Status::OK;
}

void PostgresCalibrationStore::ObserveWrite(Clock::time_point start) const {
  if (options_.metrics.write_seconds) {
    options_.metrics.write_seconds->Observe(
        std::chrono::duration<double>(Clock::now() - start).count());
  }
}

grpc::Status PostgresCalibrationStore::Insert(v1::Calibration* calibration,
                                              CalibrationData* data) {
  const Clock::time_point start = Clock::now();
  std::lock_guard<std::mutex> lock(writer_mu_);
  PostgresConnection* conn = nullptr;
  grpc::Status s = Writer(&conn);
  if (!s.ok()) return s;
  s = conn->Exec("BEGIN");
  if (s.error_code() == grpc::StatusCode::UNAVAILABLE) {
    // An idle connection the server dropped since its last use; nothing
    // was done on it, so one fresh connection may try.
    writer_.reset();
    s = Writer(&conn);
    if (s.ok()) s = conn->Exec("BEGIN");
  }
  auto fail = [this, &conn](grpc::Status status) {
    if (conn != nullptr && conn->usable()) conn->Exec("ROLLBACK");
    return status.error_code() == grpc::StatusCode::UNAVAILABLE
               ? Unavailable(status.error_message())
               : status;
  };
  if (!s.ok()) return fail(s);
  PostgresResult next;
  s = conn->Exec(
      "INSERT INTO calibration_counters AS c (id, last_version) VALUES ($1, 1) "
      "ON CONFLICT (id) DO UPDATE SET last_version = c.last_version + 1 "
      "RETURNING last_version",
      {{calibration->id()}},
      &next);
  if (!s.ok()) return fail(s);
  const std::int64_t version = std::stoll(next.value(0, 0));
  if (version > UINT32_MAX) {
    return fail(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                             "calibration \"" + calibration->id() +
                                 "\": every version number is used"));
  }
  calibration->set_version(static_cast<std::uint32_t>(version));
  calibration->set_create_time_ns(NowUnixNs());
  data->version = static_cast<int>(version);
  std::string body;
  if (!calibration->SerializeToString(&body)) {
    return fail(grpc::Status(grpc::StatusCode::INTERNAL,
                             "calibration: serialization failed"));
  }
  const v1::CalibrationSummary summary = SummarizeCalibration(*calibration);
  s = conn->Exec(
      "INSERT INTO calibrations (id, version, sensor_id, create_time_ns, "
      "has_irf_gains, has_compensation, has_pdf_compensation, body) "
      "VALUES ($1, $2, $3, $4, $5, $6, $7, $8)",
      {{calibration->id()},
       {Text(version)},
       {calibration->sensor_id()},
       {Text(calibration->create_time_ns())},
       {Bool(summary.has_irf_gains())},
       {Bool(summary.has_compensation())},
       {Bool(summary.has_pdf_compensation())},
       {body, /*binary=*/true}});
  if (!s.ok()) return fail(s);
  s = conn->Exec("SELECT pg_notify($1, $2)",
                 {{kChannel},
                  {"put " + Text(NowUnixNs()) + " " + calibration->id() + " " +
                   Text(version)}});
  if (!s.ok()) return fail(s);
  s = conn->Exec("COMMIT");
  if (!s.ok()) return fail(s);
  ObserveWrite(start);
  return grpc::Status::OK;
}

grpc::Status PostgresCalibrationStore::Remove(
    const std::string& id,
    const std::vector<std::uint32_t>& versions,
    std::uint32_t* deleted) {
  const Clock::time_point start = Clock::now();
  std::lock_guard<std::mutex> lock(writer_mu_);
  PostgresConnection* conn = nullptr;
  grpc::Status s = Writer(&conn);
  if (!s.ok()) return s;
  std::string array = "{";
  for (std::size_t i = 0; i < versions.size(); ++i) {
    if (i > 0) array += ',';
    array += Text(versions[i]);
  }
  array += "}";
  // One statement, so one transaction: the rows go and their notifications
  // are sent together, or neither.
  PostgresResult gone;
  s = conn->Exec(
      "WITH gone AS (DELETE FROM calibrations "
      "  WHERE id = $1 AND version = ANY ($2::bigint[]) RETURNING version) "
      "SELECT version, pg_notify($3, 'delete ' || $4 || ' ' || $1 || ' ' || "
      "version) "
      "FROM gone",
      {{id}, {array}, {kChannel}, {Text(NowUnixNs())}},
      &gone);
  if (!s.ok()) {
    return s.error_code() == grpc::StatusCode::UNAVAILABLE
               ? Unavailable(s.error_message())
               : s;
  }
  *deleted = static_cast<std::uint32_t>(gone.rows());
  ObserveWrite(start);
  return grpc::Status::OK;
}

}  // namespace tof::server
