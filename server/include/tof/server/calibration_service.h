#pragma once
// tof.v1.CalibrationService on the gRPC callback API.
// Reads (get, list) are answered inline from memory. Writes (put, delete,
// build-from-sweep) need the bearer token (see auth.h) and run on a
// dedicated I/O thread, because a durable write blocks on fsync.
// BuildFromSweep computes C by eq. 19 (kind SC), eq. 21 (PDF_SC) or both
// from the uploaded sweep and stores the result as a new version.

#include <memory>

#include "tof/server/auth.h"
#include "tof/server/calibration_store.h"
#include "tof/server/metrics.h"
#include "tof/v1/calibration.grpc.pb.h"
#include "tof/worker_pool.h"

namespace tof::server {

// Every method is registered raw (see raw_messages.h): a request that does
// not parse gets INVALID_ARGUMENT. Each takes the request and gives the
// response of the method's name in tof.v1.CalibrationService.
class CalibrationServiceImpl final
    : public v1::CalibrationService::WithRawCallbackMethod_PutCalibration<
          v1::CalibrationService::WithRawCallbackMethod_GetCalibration<
              v1::CalibrationService::WithRawCallbackMethod_ListCalibrations<
                  v1::CalibrationService::
                      WithRawCallbackMethod_DeleteCalibration<
                          v1::CalibrationService::
                              WithRawCallbackMethod_BuildFromSweep<
                                  v1::CalibrationService::Service>>>>> {
 public:
  // All pointers must outlive every RPC; `io` runs the writes.
  CalibrationServiceImpl(CalibrationStore* store,
                         const WriteAuthorizer* authorizer,
                         Metrics* metrics,
                         WorkerPool* io);

  grpc::ServerUnaryReactor* PutCalibration(grpc::CallbackServerContext* context,
                                           const grpc::ByteBuffer* request,
                                           grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* GetCalibration(grpc::CallbackServerContext* context,
                                           const grpc::ByteBuffer* request,
                                           grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* ListCalibrations(
      grpc::CallbackServerContext* context,
      const grpc::ByteBuffer* request,
      grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* DeleteCalibration(
      grpc::CallbackServerContext* context,
      const grpc::ByteBuffer* request,
      grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* BuildFromSweep(grpc::CallbackServerContext* context,
                                           const grpc::ByteBuffer* request,
                                           grpc::ByteBuffer* response) override;

 private:
  CalibrationStore* store_;
  const WriteAuthorizer* authorizer_;
  Metrics* metrics_;
  WorkerPool* io_;
};

// The calibration a sweep yields (eq. 19 / 21), not yet stored. Errors are
// INVALID_ARGUMENT naming the request field.
grpc::Status CalibrationFromSweep(const v1::BuildFromSweepRequest& request,
                                  v1::Calibration* out);

}  // namespace tof::server
