// Tests of the PostgreSQL calibration store against a real PostgreSQL 15
// (tests/support/postgres_cluster.h): the store contract, the schema,
// notifications between stores, and the database going away and coming back.

#include "tof/server/postgres_calibration_store.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "support/postgres_cluster.h"
#include "tof/wire/calibration_codec.h"

namespace tof::server {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;
using tof::testing::PostgresCluster;

v1::Calibration MakeCalibration(const std::string& id, double gain_phase) {
  CalibrationData data;
  data.id = id;
  data.irf_gains = PhasorVector::Constant(16, std::polar(1.0, gain_phase));
  v1::Calibration proto;
  wire::CalibrationToProto(data, &proto);
  proto.set_sensor_id("sensor-" + id);
  return proto;
}

PostgresCalibrationStore::Options FastOptions() {
  PostgresCalibrationStore::Options o;
  o.query_timeout = milliseconds(2000);
  o.reconnect_min = milliseconds(50);
  o.reconnect_max = milliseconds(400);
  o.ping_interval = milliseconds(200);
  return o;
}

std::unique_ptr<PostgresCalibrationStore> OpenStore(
    const std::string& dsn,
    PostgresCalibrationStore::Options options = FastOptions()) {
  std::unique_ptr<PostgresCalibrationStore> store;
  grpc::Status s = PostgresCalibrationStore::Open(dsn, options, &store);
  EXPECT_TRUE(s.ok()) << s.error_message();
  return store;
}

// Polls `done` every millisecond until it holds or `limit` passes; returns
// the time it took, or `limit` if it never held.
template <typename F>
Clock::duration Until(F done, Clock::duration limit) {
  const Clock::time_point start = Clock::now();
  while (!done()) {
    if (Clock::now() - start >= limit) return limit;
    std::this_thread::sleep_for(milliseconds(1));
  }
  return Clock::now() - start;
}

class PostgresStoreTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(pg_.ok()) << pg_.error(); }
  PostgresCluster pg_;
};

TEST_F(PostgresStoreTest, PutGetListDeleteKeepTheStoreContract) {
  auto store = OpenStore(pg_.dsn());
  ASSERT_TRUE(store->writable());
  EXPECT_EQ(
      store->description(),
      "postgresql://tof@127.0.0.1:" + std::to_string(pg_.port()) + "/tof");
  CalibrationStore::Entry e1, e2;
  ASSERT_TRUE(store->Put(MakeCalibration("cam", 0.1), &e1).ok());
  ASSERT_TRUE(store->Put(MakeCalibration("cam", 0.2), &e2).ok());
  EXPECT_EQ(e1.proto->version(), 1u);
  EXPECT_EQ(e2.proto->version(), 2u);
  EXPECT_EQ(e2.data->version, 2);
  CalibrationStore::Entry got;
  ASSERT_TRUE(store->Get("cam", 0, &got).ok());
  EXPECT_EQ(got.proto->version(), 2u);
  EXPECT_EQ(store->Get("cam", 9, &got).error_code(),
            grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(store->Get("bad id", 0, &got).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);

  // Validation happens before anything is stored.
  v1::Calibration invalid = MakeCalibration("cam", 0.3);
  invalid.mutable_irf_gains()->mutable_shape()->Set(0, 15);
  EXPECT_EQ(store->Put(invalid, nullptr).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  std::string rows;
  ASSERT_EQ(pg_.Psql("tof", "SELECT count(*) FROM calibrations", &rows), 0);
  EXPECT_EQ(rows, "2");

  // The summary columns hold what List reports.
  ASSERT_EQ(pg_.Psql("tof",
                     "SELECT sensor_id || ' ' || has_irf_gains || ' ' || "
                     "has_compensation FROM calibrations WHERE version = 2",
                     &rows),
            0);
  EXPECT_EQ(rows, "sensor-cam true false");
  std::vector<v1::CalibrationSummary> list;
  ASSERT_TRUE(store->List("", &list).ok());
  ASSERT_EQ(list.size(), 2u);
  EXPECT_TRUE(list[1].has_irf_gains());

  std::uint32_t deleted = 0;
  ASSERT_TRUE(store->Delete("cam", 0, &deleted).ok());
  EXPECT_EQ(deleted, 2u);
  ASSERT_TRUE(store->Put(MakeCalibration("cam", 0.4), &e1).ok());
  EXPECT_EQ(e1.proto->version(), 3u);  // deleted numbers stay used

  // A new store (a restarted replica) reads what is there, numbers included.
  store.reset();
  auto again = OpenStore(pg_.dsn());
  ASSERT_TRUE(again->Get("cam", 3, &got).ok());
  EXPECT_NEAR(std::arg(got.data->irf_gains(0)), 0.4, 1e-12);
  EXPECT_EQ(again->version_count(), 1u);
  ASSERT_TRUE(again->Put(MakeCalibration("cam", 0.5), &e1).ok());
  EXPECT_EQ(e1.proto->version(), 4u);
}

TEST_F(PostgresStoreTest,
       SchemaMigrationsAreRecordedOnceWhateverTheReplicaCount) {
  {
    // Three replicas starting together on an empty database.
    std::vector<std::thread> starts;
    std::vector<std::unique_ptr<PostgresCalibrationStore>> stores(3);
    for (auto& s : stores) {
      starts.emplace_back([&s, this] { s = OpenStore(pg_.dsn()); });
    }
    for (auto& t : starts) t.join();
    for (auto& s : stores) {
      ASSERT_NE(s, nullptr);
      EXPECT_TRUE(s->writable());
    }
  }
  auto later = OpenStore(pg_.dsn());
  std::string rows;
  ASSERT_EQ(
      pg_.Psql(
          "tof",
          "SELECT string_agg(version::text, ',') FROM tof_schema_migrations",
          &rows),
      0);
  EXPECT_EQ(rows, "1");
}

TEST_F(PostgresStoreTest, OtherStoresSeeWritesAndDeletesWithinASecond) {
  auto writer = OpenStore(pg_.dsn());
  auto reader = OpenStore(pg_.dsn());
  CalibrationStore::Entry e;
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(writer->Put(MakeCalibration("cam", 0.01 * i), &e).ok());
    const std::uint32_t v = e.proto->version();
    const auto seen = Until(
        [&] {
          CalibrationStore::Entry got;
          return reader->Get("cam", v, &got).ok();
        },
        std::chrono::seconds(1));
    EXPECT_LT(seen, std::chrono::seconds(1)) << "version " << v;
  }
  CalibrationStore::Entry got;
  ASSERT_TRUE(reader->Get("cam", 7, &got).ok());
  EXPECT_NEAR(std::arg(got.data->irf_gains(0)), 0.06, 1e-12);
  std::uint32_t deleted = 0;
  ASSERT_TRUE(writer->Delete("cam", 7, &deleted).ok());
  const auto gone = Until(
      [&] {
        CalibrationStore::Entry g;
        return reader->Get("cam", 7, &g).error_code() ==
               grpc::StatusCode::NOT_FOUND;
      },
      std::chrono::seconds(1));
  EXPECT_LT(gone, std::chrono::seconds(1));
  // The snapshot a stream held keeps its data.
  EXPECT_NEAR(std::arg(got.data->irf_gains(0)), 0.06, 1e-12);
}

TEST_F(PostgresStoreTest,
       DatabaseGoneServesTheCacheRefusesWritesFastAndRecovers) {
  auto store = OpenStore(pg_.dsn());
  auto other = OpenStore(pg_.dsn());
  CalibrationStore::Entry held;
  ASSERT_TRUE(store->Put(MakeCalibration("cam", 0.1), &held).ok());

  pg_.Stop(/*immediate=*/true);
  const auto noticed =
      Until([&] { return !store->writable(); }, std::chrono::seconds(5));
  EXPECT_LT(noticed, std::chrono::seconds(2));

  // Reads from the snapshot go on.
  CalibrationStore::Entry got;
  ASSERT_TRUE(store->Get("cam", 0, &got).ok());
  EXPECT_EQ(got.proto->version(), 1u);
  // Writes fail fast, naming the store.
  const Clock::time_point start = Clock::now();
  grpc::Status s = store->Put(MakeCalibration("cam", 0.2), nullptr);
  const auto took = Clock::now() - start;
  EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_NE(s.error_message().find(store->description()), std::string::npos)
      << s.error_message();
  EXPECT_LT(took, milliseconds(500));
  std::uint32_t deleted = 0;
  EXPECT_EQ(store->Delete("cam", 1, &deleted).error_code(),
            grpc::StatusCode::UNAVAILABLE);

  ASSERT_TRUE(pg_.Start());
  const auto recovered =
      Until([&] { return store->writable(); }, std::chrono::seconds(10));
  EXPECT_LT(recovered, std::chrono::seconds(3));
  ASSERT_TRUE(other->WaitWritable(std::chrono::seconds(10)));
  CalibrationStore::Entry e;
  grpc::Status put = store->Put(MakeCalibration("cam", 0.3), &e);
  ASSERT_TRUE(put.ok()) << put.error_message();
  EXPECT_EQ(e.proto->version(), 2u);
  const auto seen = Until([&] { return other->Get("cam", 2, &got).ok(); },
                          std::chrono::seconds(2));
  EXPECT_LT(seen, std::chrono::seconds(1));
}

// Writes made while a replica was disconnected reach it by the re-read at
// reconnect, not only by notifications (which it could not receive).
TEST_F(PostgresStoreTest, AReplicaThatWasAwayCatchesUpOnReconnect) {
  PostgresCalibrationStore::Options slow = FastOptions();
  auto writer = OpenStore(pg_.dsn());
  auto reader = OpenStore(pg_.dsn(), slow);
  ASSERT_TRUE(writer->Put(MakeCalibration("a", 0.1), nullptr).ok());
  // Everything the reader knows is dropped with its connections.
  ASSERT_EQ(
      pg_.Psql(
          "tof",
          "SELECT pg_terminate_backend(pid) FROM pg_stat_activity "
          "WHERE application_name = 'tof-server' AND pid <> pg_backend_pid()"),
      0);
  ASSERT_TRUE(writer->WaitWritable(std::chrono::seconds(5)));
  // Written while the reader may still be reconnecting.
  CalibrationStore::Entry e;
  grpc::Status put = grpc::Status::CANCELLED;
  Until([&] { return (put = writer->Put(MakeCalibration("b", 0.2), &e)).ok(); },
        std::chrono::seconds(5));
  ASSERT_TRUE(put.ok()) << put.error_message();
  const auto seen = Until(
      [&] {
        CalibrationStore::Entry got;
        return reader->Get("b", 1, &got).ok();
      },
      std::chrono::seconds(5));
  EXPECT_LT(seen, std::chrono::seconds(2));
}

TEST_F(PostgresStoreTest, AStoreStartedBeforeItsDatabaseWaitsForIt) {
  pg_.Stop(/*immediate=*/false);
  auto store = OpenStore(pg_.dsn());
  EXPECT_FALSE(store->writable());
  EXPECT_EQ(store->Put(MakeCalibration("cam", 0.1), nullptr).error_code(),
            grpc::StatusCode::UNAVAILABLE);
  ASSERT_TRUE(pg_.Start());
  ASSERT_TRUE(store->WaitWritable(std::chrono::seconds(10)));
  EXPECT_TRUE(store->Put(MakeCalibration("cam", 0.1), nullptr).ok());
}

TEST_F(PostgresStoreTest, CorruptRowsAreSkippedNotFatal) {
  {
    auto store = OpenStore(pg_.dsn());
    ASSERT_TRUE(store->Put(MakeCalibration("good", 0.1), nullptr).ok());
  }
  ASSERT_EQ(
      pg_.Psql("tof",
               "INSERT INTO calibration_counters VALUES ('junk', 1); "
               "INSERT INTO calibrations VALUES ('junk', 1, '', 0, false, "
               "false, false, '\\\\xffffffff')"),
      0);
  auto store = OpenStore(pg_.dsn());
  EXPECT_EQ(store->version_count(), 1u);
  CalibrationStore::Entry got;
  EXPECT_TRUE(store->Get("good", 1, &got).ok());
  EXPECT_EQ(store->Get("junk", 1, &got).error_code(),
            grpc::StatusCode::NOT_FOUND);
}

TEST(PostgresStoreOpen, ABadConnectionStringIsAnInvalidArgument) {
  std::unique_ptr<PostgresCalibrationStore> store;
  grpc::Status s = PostgresCalibrationStore::Open(
      "host=x bogus_option=1", FastOptions(), &store);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("bogus_option"), std::string::npos)
      << s.error_message();
}

TEST(PostgresStoreOpen, TheDescriptionNeverShowsThePassword) {
  PostgresDsn dsn;
  ASSERT_TRUE(
      ParsePostgresDsn(
          "postgresql://tof:hunter2@db.example:6543/cal?sslmode=require", &dsn)
          .ok());
  EXPECT_EQ(dsn.description, "postgresql://tof@db.example:6543/cal");
  ASSERT_TRUE(
      ParsePostgresDsn("host=db user=u password=hunter2 dbname=d", &dsn).ok());
  EXPECT_EQ(dsn.description, "postgresql://u@db:5432/d");
}

}  // namespace
}  // namespace tof::server
