#pragma once
// The calibration store: a directory on disk, mirrored in memory.
//
// Layout: <dir>/<id>/v<version>.pb, each a serialized tof.v1.Calibration.
// Ids follow tof::wire::IsValidCalibrationId, so they are safe path
// components. Every write is atomic and durable: the bytes go to a temporary
// file in the same directory (".v<version>.pb.tmp-..."), which is fsync'ed,
// renamed over the final name, and the directory is fsync'ed. A crash at any
// point leaves either the old state or the new one; leftover temporary files
// are deleted at the next Open.
//
// Open loads every file; a corrupt or inconsistent file (unparsable, fails
// validation, id/version not matching its path) is reported in
// load_report().problems and skipped - never fatal.
//
// Versions are assigned by Put: one more than the highest version the id ever
// had, starting at 1. Delete records that number in <dir>/<id>/last_version
// (a decimal number; the id's directory stays for it), so a deleted
// version's number is not handed out again after a restart either, and a
// client pinned to a version never silently gets other data. Readers get
// immutable snapshots (shared_ptr<const ...>), so a stream keeps the
// calibration it started with while new versions are written.
//
// Thread-safe.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <grpcpp/support/status.h>

#include "tof/calibration.h"
#include "tof/v1/calibration.pb.h"

namespace tof::server {

class CalibrationStore final {
 public:
  struct Entry {
    std::shared_ptr<const v1::Calibration> proto;
    std::shared_ptr<const CalibrationData> data;
  };
  struct LoadReport {
    int loaded = 0;
    int removed_temp_files = 0;
    std::vector<std::string> problems;  // one line per skipped file
  };

  // Creates `dir` if needed and loads it. Fails (INTERNAL) only when the
  // directory cannot be created or listed.
  static grpc::Status Open(const std::string& dir,
                           std::unique_ptr<CalibrationStore>* out);

  const std::string& dir() const { return dir_; }
  const LoadReport& load_report() const { return report_; }

  // Validates `calibration` (id, arrays, consistency; INVALID_ARGUMENT
  // naming the field), assigns version and create_time_ns, writes it
  // durably and returns the stored entry. INTERNAL when the disk write
  // fails (nothing is stored then).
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

  // Number of stored versions, all ids.
  std::size_t version_count() const;

  // Test hook: runs after the temporary file is written and synced, before
  // the rename. A hook that throws simulates a crash mid-write.
  void SetBeforeRenameHookForTest(std::function<void(const std::string&)> hook);

  // "<dir>/<id>/v<version>.pb".
  std::string PathFor(const std::string& id, std::uint32_t version) const;

 private:
  explicit CalibrationStore(std::string dir) : dir_(std::move(dir)) {}
  void Load();
  // Writes <dir>/<id>/<file_name> atomically and durably (see above).
  grpc::Status WriteDurably(const std::string& id,
                            const std::string& file_name,
                            const std::string& bytes);

  const std::string dir_;
  LoadReport report_;
  std::mutex write_mu_;  // serialises writers (disk I/O outside mu_)
  mutable std::mutex mu_;
  std::map<std::string, std::map<std::uint32_t, Entry>> entries_;
  std::map<std::string, std::uint32_t> last_version_;
  std::function<void(const std::string&)> before_rename_hook_;
  std::uint64_t temp_counter_ = 0;
};

}  // namespace tof::server
