#pragma once
// Opens the calibration store that --calibration-store names:
//   dir:PATH                       DirectoryCalibrationStore (one machine)
//   postgresql://... postgres://...  PostgresCalibrationStore (any number of
//   host=... dbname=... (libpq)      replicas)
// INVALID_ARGUMENT names what is wrong with `spec`; other errors are the
// backend's (a directory that cannot be created).

#include <memory>
#include <string>

#include "tof/server/calibration_store.h"

namespace tof::server {

grpc::Status OpenCalibrationStore(const std::string& spec,
                                  const CalibrationStoreMetrics& metrics,
                                  std::unique_ptr<CalibrationStore>* out);

}  // namespace tof::server
