#pragma once
// The calibration store in a directory (--calibration-store dir:PATH), safe
// for several processes sharing it.
//
// Layout: <dir>/<id>/v<version>.pb, each a serialized tof.v1.Calibration
// (ids follow tof::wire::IsValidCalibrationId, so they are safe path
// components), and <dir>/<id>/v<version>.deleted, an empty tombstone for
// each deleted version. Every file is created once and never overwritten:
// - Put writes the bytes to a temporary file in the id's directory
//   (".v<version>.pb.tmp-<host>-<pid>-<n>", locked with flock from before
//   its first byte until it is removed), fsyncs it, and link()s it to
//   v<version>.pb, which fails if the name exists: another process took that
//   number, so Put re-scans and tries the next one. Then the temporary name is
//   removed and the directory fsync'ed. A crash leaves the old state or the new
//   one.
// - Delete creates the tombstone (O_EXCL), fsyncs the directory, then
//   removes the version file. A number with a version file or a tombstone
//   is never handed out again, by any process, after any restart. A legacy
//   <dir>/<id>/last_version file (a decimal number) also counts as used.
// - Temporary files whose writer is gone (unlocked, and not empty or older
//   than 10 s) are deleted by the next scan.
//
// Other processes' writes reach the snapshot when Get or List misses an id's
// version (the id's directory is re-scanned then) and by a full re-scan
// every `rescan_interval`. A corrupt or inconsistent file (unparsable,
// invalid, id/version not matching its path) is reported and skipped, never
// fatal. What a directory on a network file system guarantees is in
// deploy/README.md ("Sharing a calibration directory").

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tof/server/calibration_store.h"
#include "tof/server/file_system.h"

namespace tof::server {

class DirectoryCalibrationStore final : public CalibrationStore {
 public:
  struct Options {
    // Full re-scan period; 0 = never (only on a miss).
    std::chrono::milliseconds rescan_interval{1000};
    CalibrationStoreMetrics metrics;
    // The calls writes are made durable with; null = the real ones.
    FileSystem* file_system = nullptr;
  };
  struct LoadReport {
    int loaded = 0;
    int removed_temp_files = 0;
    std::vector<std::string> problems;  // one line per skipped file
  };

  // Creates `dir` if needed and loads it. Fails (INTERNAL) only when the
  // directory cannot be created or listed.
  static grpc::Status Open(const std::string& dir,
                           const Options& options,
                           std::unique_ptr<DirectoryCalibrationStore>* out);
  static grpc::Status Open(const std::string& dir,
                           std::unique_ptr<DirectoryCalibrationStore>* out) {
    return Open(dir, Options{}, out);
  }
  ~DirectoryCalibrationStore() override;

  std::string description() const override { return "dir:" + dir_; }
  bool writable() const override { return true; }
  const std::string& dir() const { return dir_; }
  // What Open's scan found.
  const LoadReport& load_report() const { return report_; }

  // Re-reads the whole directory into the snapshot now.
  void Rescan();

  // Test hook: runs after the temporary file is written and synced, before
  // it is linked to its version name. A hook that throws simulates a crash
  // mid-write.
  void SetBeforeLinkHookForTest(std::function<void(const std::string&)> hook);

  // "<dir>/<id>/v<version>.pb".
  std::string PathFor(const std::string& id, std::uint32_t version) const;

 protected:
  grpc::Status Insert(v1::Calibration* calibration,
                      CalibrationData* data) override;
  grpc::Status Remove(const std::string& id,
                      const std::vector<std::uint32_t>& versions,
                      std::uint32_t* deleted) override;
  void RefreshOnMiss(const std::string& id) const override;

 private:
  DirectoryCalibrationStore(std::string dir, Options options);

  // One id's directory as it is on disk now.
  struct IdScan {
    Versions live;
    std::uint32_t highest = 0;  // the highest number ever used (0: none)
  };
  // Reads <dir>/<id>, reusing the snapshot's parsed entries. Problems go to
  // `report` and the log.
  IdScan ScanId(const std::string& id, LoadReport* report) const;
  // Replaces the snapshot by the directory's contents; true if it changed.
  bool ScanAll(LoadReport* report);
  // Writes `bytes` to a new file named `final_name` in `id_dir` (see the
  // layout above). ALREADY_EXISTS when another process holds the name.
  // fsync of a directory, through fs_.
  grpc::Status SyncDirectory(const std::string& path);
  grpc::Status CreateOnce(const std::string& id_dir,
                          const std::string& final_name,
                          const std::string& bytes);
  void RescanLoop();

  const std::string dir_;
  const Options options_;
  FileSystem& fs_;
  LoadReport report_;
  // Serialises this process's writers and scans, so a scan never drops a
  // version that a write of this process is adding.
  mutable std::mutex write_mu_;
  std::function<void(const std::string&)> before_link_hook_;
  std::atomic<std::uint64_t> temp_counter_{0};

  std::mutex stop_mu_;
  std::condition_variable stop_cv_;
  bool stop_ = false;
  std::thread rescanner_;
};

}  // namespace tof::server
