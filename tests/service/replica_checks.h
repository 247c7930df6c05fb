#pragma once
// What every calibration store backend must give replicas that share it,
// checked through real tof-server processes (server_process.h) and gRPC:
// concurrent writes spread over the replicas get distinct versions 1..n,
// each readable from every replica with the bytes that were written, and a
// version written or deleted through one replica reaches new streams on the
// others.

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "service/server_fixture.h"
#include "service/server_process.h"
#include "tof/self_compensation.h"
#include "tof/units.h"
#include "tof/wire/array_codec.h"
#include "tof/wire/calibration_codec.h"

namespace tof::testing {

using ReplicaClock = std::chrono::steady_clock;

inline std::shared_ptr<grpc::Channel> ReplicaChannel(const ServerProcess& s) {
  return Connect(s.port());
}

// IRF gains whose phase encodes `tag`, so the data read back tells which
// write it was.
inline v1::Calibration TaggedCalibration(const std::string& id, int tag) {
  CalibrationData data;
  data.id = id;
  data.irf_gains = PhasorVector::Constant(16, std::polar(1.0, 1e-4 * tag));
  v1::Calibration proto;
  wire::CalibrationToProto(data, &proto);
  proto.set_sensor_id("sensor-" + std::to_string(tag));
  return proto;
}

// A calibration sweep (ideal response mixed by a fixed matrix) that
// BuildFromSweep turns into a self-compensation; `tag` goes in sensor_id.
inline v1::BuildFromSweepRequest TaggedSweep(const std::string& id, int tag) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const int n = plan.size();
  const int eta = 32;
  std::vector<double> delays(eta);
  for (int k = 0; k < eta; ++k) delays[k] = DepthToDelay(37.0 * k / eta);
  PhasorMatrix mixing = PhasorMatrix::Identity(n, n);
  for (int i = 0; i + 1 < n; ++i) mixing(i, i + 1) = Complex(0.05, -0.02);
  v1::BuildFromSweepRequest request;
  request.set_id(id);
  request.set_sensor_id("sensor-" + std::to_string(tag));
  request.set_kind(v1::COMPENSATION_KIND_SC);
  (void)wire::PackFloat64(
      delays, {static_cast<std::uint64_t>(eta)}, request.mutable_delays_s());
  wire::PackPhasorMatrix(mixing * IdealSensingMatrix(plan, delays),
                         request.mutable_measured());
  return request;
}

inline grpc::Status GetCalibration(
    const std::shared_ptr<grpc::Channel>& channel,
    const std::string& id,
    std::uint32_t version,
    v1::Calibration* out) {
  auto stub = v1::CalibrationService::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(5));
  v1::GetCalibrationRequest request;
  request.set_id(id);
  request.set_version(version);
  return stub->GetCalibration(&context, request, out);
}

inline grpc::Status DeleteCalibration(
    const std::shared_ptr<grpc::Channel>& channel,
    const std::string& id,
    std::uint32_t version) {
  auto stub = v1::CalibrationService::NewStub(channel);
  grpc::ClientContext context;
  AddToken(&context);
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(10));
  v1::DeleteCalibrationRequest request;
  request.set_id(id);
  request.set_version(version);
  v1::DeleteCalibrationResponse response;
  return stub->DeleteCalibration(&context, request, &response);
}

// Writes calibration `tag` of `id`: a PutCalibration, or every third one a
// BuildFromSweep.
inline grpc::Status WriteCalibration(
    const std::shared_ptr<grpc::Channel>& channel,
    const std::string& id,
    int tag,
    v1::Calibration* stored) {
  auto stub = v1::CalibrationService::NewStub(channel);
  grpc::ClientContext context;
  AddToken(&context);
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(20));
  if (tag % 3 == 2)
    return stub->BuildFromSweep(&context, TaggedSweep(id, tag), stored);
  v1::PutCalibrationRequest request;
  *request.mutable_calibration() = TaggedCalibration(id, tag);
  return stub->PutCalibration(&context, request, stored);
}

// One frame through ReconstructFrame with the IRF refinement, pinned to a
// TaggedCalibration (id, version): the status of the session's calibration
// lookup.
inline grpc::Status ReconstructPinned(
    const std::shared_ptr<grpc::Channel>& channel,
    const std::string& id,
    std::uint32_t version) {
  auto stub = v1::Reconstruction::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(5));
  v1::ReconstructFrameRequest request;
  *request.mutable_config() = MakeConfig(8, 8);
  request.mutable_config()->add_refinements(v1::REFINEMENT_IRF);
  request.mutable_config()->set_calibration_id(id);
  request.mutable_config()->set_calibration_version(version);
  *request.mutable_frame() = MakeFrame(1, 8, 8);
  v1::DepthResult result;
  grpc::Status s = stub->ReconstructFrame(&context, request, &result);
  if (s.ok() && result.calibration_version() != version) {
    return grpc::Status(grpc::StatusCode::INTERNAL,
                        "answered with version " +
                            std::to_string(result.calibration_version()));
  }
  return s;
}

struct ConcurrentWriteReport {
  int written = 0;
  int duplicates = 0;
  int missing = 0;     // numbers in 1..n no write got
  int mismatched = 0;  // a replica returned other bytes than were stored
  std::vector<double> latencies_s;
};

// `writes` writes of one id from `threads` client threads, call i through
// replica i % size; then every version is read back from every replica.
inline ConcurrentWriteReport WriteConcurrently(
    const std::vector<const ServerProcess*>& replicas,
    const std::string& id,
    int writes,
    int threads) {
  std::vector<std::shared_ptr<grpc::Channel>> channels;
  for (const ServerProcess* r : replicas)
    channels.push_back(ReplicaChannel(*r));
  std::mutex mu;
  std::map<std::uint32_t, std::string> stored;  // version -> serialized bytes
  ConcurrentWriteReport report;
  std::atomic<int> next{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      for (int i = next++; i < writes; i = next++) {
        v1::Calibration out;
        const auto start = ReplicaClock::now();
        grpc::Status s =
            WriteCalibration(channels[i % channels.size()], id, i, &out);
        const double took =
            std::chrono::duration<double>(ReplicaClock::now() - start).count();
        std::lock_guard<std::mutex> lock(mu);
        EXPECT_TRUE(s.ok()) << "write " << i << ": " << s.error_message();
        if (!s.ok()) continue;
        report.latencies_s.push_back(took);
        ++report.written;
        if (!stored.emplace(out.version(), out.SerializeAsString()).second) {
          ++report.duplicates;
        }
      }
    });
  }
  for (auto& t : pool) t.join();
  for (int v = 1; v <= writes; ++v) {
    auto it = stored.find(static_cast<std::uint32_t>(v));
    if (it == stored.end()) {
      ++report.missing;
      continue;
    }
    for (const auto& channel : channels) {
      v1::Calibration got;
      // A replica may learn of the version a moment after the write.
      grpc::Status s;
      WaitFor([&] { return (s = GetCalibration(channel, id, v, &got)).ok(); },
              std::chrono::milliseconds(2000));
      if (!s.ok() || got.SerializeAsString() != it->second) ++report.mismatched;
    }
  }
  return report;
}

// Time until ReconstructPinned(id, version) on `replica` gives `code`.
inline double SecondsUntilStreamsSee(
    const std::shared_ptr<grpc::Channel>& replica,
    const std::string& id,
    std::uint32_t version,
    grpc::StatusCode code,
    std::chrono::milliseconds limit) {
  const auto start = ReplicaClock::now();
  WaitFor(
      [&] {
        return ReconstructPinned(replica, id, version).error_code() == code;
      },
      limit);
  return std::chrono::duration<double>(ReplicaClock::now() - start).count();
}

inline double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

}  // namespace tof::testing
