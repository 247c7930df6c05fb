#pragma once
// tof::Status -> grpc::Status (the codes keep their meaning; the message is
// passed through unchanged).

#include <grpcpp/support/status.h>

#include "tof/status.h"

namespace tof::server {

grpc::StatusCode ToGrpcCode(StatusCode code);
grpc::Status ToGrpcStatus(const Status& status);

}  // namespace tof::server
