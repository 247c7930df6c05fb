// Three tof-server processes on one PostgreSQL database (real binaries, real
// PostgreSQL 15): concurrent writes, visibility across replicas, the
// database killed and restarted, and a replica killed while it writes.
// The figures the tests measure are printed (and recorded as test
// properties) for the project's notes.

#include <cstdio>

#include "service/replica_checks.h"
#include "support/postgres_cluster.h"

namespace tof::testing {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

class PostgresReplicasTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(pg_.ok()) << pg_.error();
    for (int i = 0; i < 3; ++i) StartReplica();
    for (auto& r : replicas_)
      ASSERT_TRUE(r->Serving()) << "replica on " << r->port();
    for (auto& r : replicas_) {
      ASSERT_TRUE(
          WaitFor([&] { return r->Serving("tof.v1.CalibrationService"); }));
    }
  }
  void StartReplica() {
    replicas_.push_back(
        std::make_unique<ServerProcess>(std::vector<std::string>{
            "--calibration-store", pg_.dsn(), "--token-file", TokenFile()}));
  }
  std::string TokenFile() {
    if (token_file_.empty()) {
      token_file_ = pg_.dir() + "/token";
      std::FILE* f = std::fopen(token_file_.c_str(), "w");
      std::fputs(kTestToken, f);
      std::fclose(f);
    }
    return token_file_;
  }
  std::vector<const ServerProcess*> All() const {
    std::vector<const ServerProcess*> out;
    for (const auto& r : replicas_) out.push_back(r.get());
    return out;
  }

  PostgresCluster pg_;
  std::string token_file_;
  std::vector<std::unique_ptr<ServerProcess>> replicas_;
};

TEST_F(PostgresReplicasTest, ConcurrentWritesGetEachVersionExactlyOnce) {
  const ConcurrentWriteReport r = WriteConcurrently(All(), "cam", 300, 24);
  EXPECT_EQ(r.written, 300);
  EXPECT_EQ(r.duplicates, 0);
  EXPECT_EQ(r.missing, 0);
  EXPECT_EQ(r.mismatched, 0);
  std::printf(
      "postgres: 3 replicas, 300 concurrent writes: written %d, duplicate "
      "versions %d, missing %d, mismatched reads %d; write latency p50 %.1f ms "
      "p99 %.1f ms\n",
      r.written,
      r.duplicates,
      r.missing,
      r.mismatched,
      1e3 * Percentile(r.latencies_s, 0.5),
      1e3 * Percentile(r.latencies_s, 0.99));
  std::string counter;
  ASSERT_EQ(
      pg_.Psql("tof",
               "SELECT last_version FROM calibration_counters WHERE id = 'cam'",
               &counter),
      0);
  EXPECT_EQ(counter, "300");
}

TEST_F(PostgresReplicasTest,
       NewStreamsOnOtherReplicasSeeWritesAndDeletesWithinASecond) {
  auto writer = ReplicaChannel(*replicas_[0]);
  std::vector<double> put_lag, delete_lag;
  for (int i = 0; i < 20; ++i) {
    v1::Calibration out;
    grpc::Status s = grpc::Status::CANCELLED;
    {
      auto stub = v1::CalibrationService::NewStub(writer);
      grpc::ClientContext context;
      AddToken(&context);
      v1::PutCalibrationRequest request;
      *request.mutable_calibration() = TaggedCalibration("lag", i);
      s = stub->PutCalibration(&context, request, &out);
    }
    ASSERT_TRUE(s.ok()) << s.error_message();
    for (int r = 1; r < 3; ++r) {
      const double t = SecondsUntilStreamsSee(ReplicaChannel(*replicas_[r]),
                                              "lag",
                                              out.version(),
                                              grpc::StatusCode::OK,
                                              milliseconds(3000));
      EXPECT_LT(t, 1.0) << "replica " << r << " version " << out.version();
      put_lag.push_back(t);
    }
    if (i % 2 == 1) {
      ASSERT_TRUE(DeleteCalibration(writer, "lag", out.version()).ok());
      for (int r = 1; r < 3; ++r) {
        const double t = SecondsUntilStreamsSee(ReplicaChannel(*replicas_[r]),
                                                "lag",
                                                out.version(),
                                                grpc::StatusCode::NOT_FOUND,
                                                milliseconds(3000));
        EXPECT_LT(t, 1.0) << "replica " << r << " delete of " << out.version();
        delete_lag.push_back(t);
      }
    }
  }
  std::printf(
      "postgres: write on replica 1 -> new stream on replicas 2, 3 sees it: "
      "p50 %.1f ms p99 %.1f ms (%zu samples); delete: p50 %.1f ms p99 %.1f "
      "ms\n",
      1e3 * Percentile(put_lag, 0.5),
      1e3 * Percentile(put_lag, 0.99),
      put_lag.size(),
      1e3 * Percentile(delete_lag, 0.5),
      1e3 * Percentile(delete_lag, 0.99));
}

// The database killed mid-run: a running stream goes on, reads are served,
// writes fail fast with UNAVAILABLE and health says so; after a restart the
// replicas take writes again without being restarted.
TEST_F(PostgresReplicasTest,
       DatabaseKilledMidRunStreamsGoOnWritesFailFastThenRecover) {
  auto channel = ReplicaChannel(*replicas_[0]);
  v1::Calibration stored;
  ASSERT_TRUE(WriteCalibration(channel, "cam", 0, &stored).ok());

  // A stream pinned to the calibration, open across the outage.
  auto stub = v1::Reconstruction::NewStub(channel);
  grpc::ClientContext stream_context;
  auto stream = stub->Reconstruct(&stream_context);
  v1::StreamConfig config = MakeConfig(8, 8);
  config.add_refinements(v1::REFINEMENT_IRF);
  config.set_calibration_id("cam");
  ASSERT_TRUE(stream->Write(ConfigRequest(config)));
  std::uint64_t frame_id = 0;
  auto one_frame = [&] {
    if (!stream->Write(FrameRequest(MakeFrame(++frame_id, 8, 8)))) return false;
    v1::DepthResult response;
    return stream->Read(&response) && response.frame_id() == frame_id &&
           response.calibration_version() == stored.version();
  };
  ASSERT_TRUE(one_frame());

  pg_.Stop(/*immediate=*/true);
  const auto killed = ReplicaClock::now();
  ASSERT_TRUE(WaitFor(
      [&] { return !replicas_[1]->Serving("tof.v1.CalibrationService"); },
      seconds(5)));
  const double health_s =
      std::chrono::duration<double>(ReplicaClock::now() - killed).count();
  EXPECT_TRUE(replicas_[1]->Serving("tof.v1.Reconstruction"));
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(one_frame()) << "frame " << frame_id;
  v1::Calibration got;
  EXPECT_TRUE(
      GetCalibration(ReplicaChannel(*replicas_[2]), "cam", 1, &got).ok());

  std::vector<double> refused_s;
  for (int r = 0; r < 3; ++r) {
    v1::Calibration out;
    const auto start = ReplicaClock::now();
    grpc::Status s =
        WriteCalibration(ReplicaChannel(*replicas_[r]), "cam", 3 * r, &out);
    refused_s.push_back(
        std::chrono::duration<double>(ReplicaClock::now() - start).count());
    EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAVAILABLE)
        << s.error_message();
    EXPECT_NE(s.error_message().find("postgresql://tof@127.0.0.1"),
              std::string::npos)
        << s.error_message();
    EXPECT_LT(refused_s.back(),
              6.0);  // within the query timeout, never hanging
  }

  ASSERT_TRUE(pg_.Start());
  const auto restarted = ReplicaClock::now();
  std::vector<double> recovery_s;
  for (int r = 0; r < 3; ++r) {
    ASSERT_TRUE(WaitFor(
        [&] { return replicas_[r]->Serving("tof.v1.CalibrationService"); },
        seconds(15)))
        << "replica " << r;
    recovery_s.push_back(
        std::chrono::duration<double>(ReplicaClock::now() - restarted).count());
  }
  v1::Calibration after;
  ASSERT_TRUE(
      WriteCalibration(ReplicaChannel(*replicas_[2]), "cam", 3, &after).ok());
  EXPECT_EQ(after.version(), 2u);
  EXPECT_TRUE(one_frame());
  stream->WritesDone();
  v1::DepthResult rest;
  while (stream->Read(&rest)) {
  }
  EXPECT_TRUE(stream->Finish().ok());
  std::printf(
      "postgres killed: health NOT_SERVING after %.2f s; writes refused in "
      "%.1f / %.1f / %.1f ms; after restart, writable again in %.2f / %.2f / "
      "%.2f s (replicas 1-3)\n",
      health_s,
      1e3 * refused_s[0],
      1e3 * refused_s[1],
      1e3 * refused_s[2],
      recovery_s[0],
      recovery_s[1],
      recovery_s[2]);
}

// A replica SIGKILLed while it writes: every row in the database is whole
// (parses, matches its key), every acknowledged version is there, and the
// counter is at least the highest version.
TEST_F(PostgresReplicasTest, AReplicaKilledWhileWritingLeavesNoHalfWrittenRow) {
  auto victim = ReplicaChannel(*replicas_[2]);
  std::atomic<bool> stop{false};
  std::mutex mu;
  std::vector<std::uint32_t> acknowledged;
  std::vector<std::thread> writers;
  for (int t = 0; t < 4; ++t) {
    writers.emplace_back([&, t] {
      for (int i = 0; !stop; ++i) {
        v1::Calibration out;
        if (WriteCalibration(victim, "killed", 100 * t + i, &out).ok()) {
          std::lock_guard<std::mutex> lock(mu);
          acknowledged.push_back(out.version());
        }
      }
    });
  }
  ASSERT_TRUE(WaitFor([&] {
    std::lock_guard<std::mutex> lock(mu);
    return acknowledged.size() >= 20;
  }));
  replicas_[2]->Kill(SIGKILL);
  stop = true;
  for (auto& t : writers) t.join();

  // Read everything back through a fresh replica (a full load of the table).
  StartReplica();
  ASSERT_TRUE(replicas_.back()->Serving("tof.v1.CalibrationService"));
  auto fresh = ReplicaChannel(*replicas_.back());
  auto stub = v1::CalibrationService::NewStub(fresh);
  grpc::ClientContext context;
  v1::ListCalibrationsRequest request;
  request.set_id("killed");
  v1::ListCalibrationsResponse list;
  ASSERT_TRUE(stub->ListCalibrations(&context, request, &list).ok());
  std::string rows;
  ASSERT_EQ(pg_.Psql("tof",
                     "SELECT count(*) FROM calibrations WHERE id = 'killed'",
                     &rows),
            0);
  EXPECT_EQ(std::to_string(list.calibrations_size()), rows)
      << "rows the fresh replica could not load";
  for (std::uint32_t v : acknowledged) {
    v1::Calibration got;
    EXPECT_TRUE(GetCalibration(fresh, "killed", v, &got).ok())
        << "version " << v;
  }
  std::string counter;
  ASSERT_EQ(
      pg_.Psql(
          "tof",
          "SELECT (SELECT last_version FROM calibration_counters WHERE id = "
          "'killed') >= (SELECT max(version) FROM calibrations WHERE id = "
          "'killed')",
          &counter),
      0);
  EXPECT_EQ(counter, "t");
  std::printf(
      "replica SIGKILLed while writing: %zu writes acknowledged, %d rows "
      "stored, all loadable\n",
      acknowledged.size(),
      list.calibrations_size());
}

}  // namespace
}  // namespace tof::testing
