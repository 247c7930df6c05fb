#include "tof/server/calibration_store_factory.h"

#include "tof/server/directory_calibration_store.h"
#include "tof/server/postgres_calibration_store.h"

namespace tof::server {
namespace {

bool StartsWith(const std::string& s, const char* prefix) {
  return s.rfind(prefix, 0) == 0;
}

}  // namespace

grpc::Status OpenCalibrationStore(const std::string& spec,
                                  const CalibrationStoreMetrics& metrics,
                                  std::unique_ptr<CalibrationStore>* out) {
  if (StartsWith(spec, "dir:")) {
    const std::string path = spec.substr(4);
    if (path.empty()) {
      return grpc::Status(
          grpc::StatusCode::INVALID_ARGUMENT,
          "\"dir:\" needs a path (dir:/var/lib/tof/calibrations)");
    }
    DirectoryCalibrationStore::Options options;
    options.metrics = metrics;
    std::unique_ptr<DirectoryCalibrationStore> store;
    grpc::Status s = DirectoryCalibrationStore::Open(path, options, &store);
    if (s.ok()) *out = std::move(store);
    return s;
  }
  if (StartsWith(spec, "postgresql://") || StartsWith(spec, "postgres://") ||
      spec.find('=') != std::string::npos) {
    PostgresCalibrationStore::Options options;
    options.metrics = metrics;
    std::unique_ptr<PostgresCalibrationStore> store;
    grpc::Status s = PostgresCalibrationStore::Open(spec, options, &store);
    if (s.ok()) *out = std::move(store);
    return s;
  }
  // Echoed only when it cannot hold a password ("user:secret@host").
  const std::string shown =
      spec.find('@') == std::string::npos ? "\"" + spec + "\"" : "the value";
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                      shown +
                          " is neither dir:PATH nor a PostgreSQL connection "
                          "string (postgresql://user@host:port/dbname or "
                          "\"host=... dbname=...\")");
}

}  // namespace tof::server
