#pragma once
// The calibration store in PostgreSQL (--calibration-store
// postgresql://... or a libpq key-value DSN), shared by every replica.
//
// Schema (created and migrated at start-up by versioned, idempotent
// migrations under an advisory lock; tof_schema_migrations records them):
//   calibration_counters(id PRIMARY KEY, last_version): the highest version
//     each id ever had. It is never decremented, so deleted numbers stay used.
//   calibrations(id, version, PRIMARY KEY (id, version), sensor_id,
//     create_time_ns, has_irf_gains, has_compensation, has_pdf_compensation,
//     body bytea): the serialized tof.v1.Calibration plus List's summary.
// Put takes the next number from the id's counter row (INSERT ... ON
// CONFLICT DO UPDATE ... RETURNING) in the same transaction that inserts the
// version, so two replicas can never hand out one number; a crash before
// COMMIT leaves nothing. Every write NOTIFYs channel tof_calibrations
// ("put|delete <sent_ns> <id> <version>").
//
// Each replica keeps every version in its snapshot and serves reads from it.
// A listener connection LISTENs and applies other replicas' writes as their
// notifications arrive (well within 1 s); on every (re)connect it re-reads
// the whole table, so nothing missed while disconnected stays missed.
//
// The database going away: the snapshot stays (running streams and reads go
// on), writable() turns false and writes fail at once with UNAVAILABLE
// naming the store; every query waits at most `query_timeout`; the listener
// reconnects with jittered exponential backoff and writable() turns true
// again when it has re-read the table.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "tof/server/calibration_store.h"
#include "tof/server/postgres_connection.h"

namespace tof::server {

class PostgresCalibrationStore final : public CalibrationStore {
 public:
  struct Options {
    std::chrono::milliseconds query_timeout{5000};
    std::chrono::milliseconds reconnect_min{100};
    std::chrono::milliseconds reconnect_max{5000};
    // The listener checks an idle connection this often (a server that
    // stopped answering without closing it is found within this plus
    // query_timeout).
    std::chrono::milliseconds ping_interval{2000};
    CalibrationStoreMetrics metrics;
  };

  // INVALID_ARGUMENT when `dsn` does not parse. Tries to connect, migrate and
  // load once (bounded by the DSN's connect_timeout and query_timeout); if
  // the database is not reachable the store starts empty and not writable,
  // and keeps trying in the background.
  static grpc::Status Open(const std::string& dsn,
                           const Options& options,
                           std::unique_ptr<PostgresCalibrationStore>* out);
  ~PostgresCalibrationStore() override;

  std::string description() const override { return dsn_.description; }
  bool writable() const override { return up_.load(); }

  // Waits until writable() or `timeout` passes; returns writable().
  bool WaitWritable(std::chrono::milliseconds timeout) const;

 protected:
  grpc::Status Insert(v1::Calibration* calibration,
                      CalibrationData* data) override;
  grpc::Status Remove(const std::string& id,
                      const std::vector<std::uint32_t>& versions,
                      std::uint32_t* deleted) override;

 private:
  PostgresCalibrationStore(PostgresDsn dsn, Options options);

  // Connects the listener, LISTENs, migrates and re-reads the table.
  grpc::Status ConnectListener();
  grpc::Status LoadAll(PostgresConnection& conn);
  void ListenLoop();
  void Apply(const PostgresNotification& notification);
  void SetUp(bool up, const std::string& reason);
  grpc::Status Unavailable(const std::string& why) const;
  // The writer connection, connected if needed; UNAVAILABLE if it cannot be.
  grpc::Status Writer(PostgresConnection** out);
  void ObserveWrite(std::chrono::steady_clock::time_point start) const;

  const PostgresDsn dsn_;
  const Options options_;

  std::atomic<bool> up_{false};
  mutable std::mutex state_mu_;
  mutable std::condition_variable state_cv_;
  std::string down_reason_;
  bool stop_ = false;

  std::mutex writer_mu_;
  std::unique_ptr<PostgresConnection> writer_;

  std::unique_ptr<PostgresConnection> listener_;  // the listener thread's
  int wake_fd_ = -1;  // eventfd: wakes the listener to stop
  std::thread listener_thread_;
};

// Applies the schema migrations this server knows to `conn`'s database.
grpc::Status MigratePostgresSchema(PostgresConnection& conn);

}  // namespace tof::server
