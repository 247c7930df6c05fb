#pragma once
// The calibration store: one contract, two backends (a directory on disk,
// directory_calibration_store.h; PostgreSQL, postgres_calibration_store.h),
// chosen by --calibration-store (calibration_store_factory.h).
//
// The contract every backend keeps:
// - Put validates before anything is stored (INVALID_ARGUMENT naming the
//   field) and assigns the version: one more than the highest version the id
//   ever had in the backing store, starting at 1, unique across every process
//   sharing it. Deleted numbers are never handed out again, so a client
//   pinned to (id, version) never gets other data under it.
// - Get with version 0 means the latest version.
// - Reads are served from this process's in-memory snapshot; entries are
//   immutable (shared_ptr<const ...>), so a stream keeps the calibration it
//   started with while versions are written or deleted. Versions written or
//   deleted through other processes reach the snapshot (how fast is the
//   backend's promise).
// - Writes that the backing store cannot take now fail with UNAVAILABLE and
//   a message naming the store; writable() says whether they can be made.
//
// Thread-safe.

#include <grpcpp/support/status.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "tof/calibration.h"
#include "tof/v1/calibration.pb.h"

namespace tof::server {

// Where a store reports itself; any member may be null.
struct CalibrationStoreMetrics {
  prometheus::Gauge* up = nullptr;                      // 1 while writable()
  prometheus::Histogram* write_seconds = nullptr;       // one Put or Delete
  prometheus::Histogram* notify_lag_seconds = nullptr;  // another process's
                                                        // write -> snapshot
};

class CalibrationStore {
 public:
  struct Entry {
    std::shared_ptr<const v1::Calibration> proto;
    std::shared_ptr<const CalibrationData> data;
  };

  virtual ~CalibrationStore() = default;
  CalibrationStore(const CalibrationStore&) = delete;
  CalibrationStore& operator=(const CalibrationStore&) = delete;

  // What the store is, for logs and error messages, without credentials:
  // "dir:/var/lib/tof/calibrations", "postgresql://db:5432/tof".
  virtual std::string description() const = 0;
  // True while writes can be made (always, for a reachable directory).
  virtual bool writable() const = 0;

  // Validates `calibration` (id, arrays, consistency), assigns version and
  // create_time_ns, stores it durably and returns the stored entry.
  // INVALID_ARGUMENT for a bad calibration; UNAVAILABLE or INTERNAL when the
  // backing store fails (nothing is stored then).
  grpc::Status Put(v1::Calibration calibration, Entry* out);
  // version 0 = latest. NOT_FOUND when absent, INVALID_ARGUMENT for a bad id.
  grpc::Status Get(const std::string& id,
                   std::uint32_t version,
                   Entry* out) const;
  // Every stored version (of `id` alone when not empty), by id then version.
  grpc::Status List(const std::string& id,
                    std::vector<v1::CalibrationSummary>* out) const;
  // version 0 = every version of `id`. NOT_FOUND when nothing matched.
  grpc::Status Delete(const std::string& id,
                      std::uint32_t version,
                      std::uint32_t* deleted);

  // Number of versions in the snapshot, all ids.
  std::size_t version_count() const;

  // `observer` runs (on any thread, without the store's locks held) whenever
  // the snapshot or writable() may have changed. One observer; set it before
  // serving.
  void SetObserver(std::function<void()> observer);

 protected:
  CalibrationStore() = default;

  // Stores `calibration` (valid, version and create_time_ns not yet set)
  // under a new version; sets them in `calibration` and `data`.
  virtual grpc::Status Insert(v1::Calibration* calibration,
                              CalibrationData* data) = 0;
  // Removes the listed versions of `id` from the backing store; *deleted =
  // how many it removed.
  virtual grpc::Status Remove(const std::string& id,
                              const std::vector<std::uint32_t>& versions,
                              std::uint32_t* deleted) = 0;
  // Get found nothing for (id, version): a backend that can learn of other
  // processes' writes cheaply looks now. Default: nothing.
  virtual void RefreshOnMiss(const std::string& /*id*/) const {}

  // The snapshot: a cache of the backing store, so refreshing it is const.
  // Every version of an id, by version.
  using Versions = std::map<std::uint32_t, Entry>;
  void SnapshotPut(Entry entry) const;
  void SnapshotErase(const std::string& id, std::uint32_t version) const;
  // Replaces the versions of `id` (all ids with ReplaceAll); empty erases.
  // True if the set of versions changed.
  bool SnapshotReplace(const std::string& id, Versions versions) const;
  bool SnapshotReplaceAll(std::map<std::string, Versions> all) const;
  // The cached entry of (id, version), if any.
  bool SnapshotFind(const std::string& id,
                    std::uint32_t version,
                    Entry* out) const;
  std::vector<std::uint32_t> SnapshotVersions(const std::string& id) const;
  void NotifyObserver() const;

 private:
  grpc::Status FindInSnapshot(const std::string& id,
                              std::uint32_t version,
                              Entry* out) const;

  mutable std::mutex mu_;
  mutable std::map<std::string, Versions> entries_;
  std::function<void()> observer_;
};

// Checks a calibration id (wire::ValidateCalibrationId) as a gRPC status:
// INVALID_ARGUMENT naming `field`.
grpc::Status CheckCalibrationId(const std::string& id, const char* field);

// Wall-clock time, ns since the Unix epoch (create_time_ns).
std::int64_t NowUnixNs();

// The List summary of a stored calibration.
v1::CalibrationSummary SummarizeCalibration(const v1::Calibration& c);

// A parsed, validated calibration from stored bytes, or the reason it is
// not one (unparsable, invalid, or not holding `id` / `version`).
grpc::Status DecodeStoredCalibration(const std::string& bytes,
                                     const std::string& id,
                                     std::uint32_t version,
                                     CalibrationStore::Entry* out);

}  // namespace tof::server
