#pragma once
// Authorization of calibration-changing RPCs (put, delete, build-from-sweep).
// The client sends metadata "authorization: Bearer <token>".
//   token configured, header missing or not "Bearer ..."  -> UNAUTHENTICATED
//   token configured, wrong token                          -> PERMISSION_DENIED
//   no token configured                                    -> PERMISSION_DENIED
//       unless unauthenticated writes are explicitly allowed
// Tokens are compared in constant time.

#include <grpcpp/server_context.h>

#include <string>

namespace tof::server {

class WriteAuthorizer final {
 public:
  WriteAuthorizer(std::string token, bool allow_unauthenticated_writes);

  grpc::Status Check(const grpc::ServerContextBase& context) const;
  // Same, on the raw value of the authorization header (nullptr = absent).
  grpc::Status CheckHeader(const std::string* authorization) const;

 private:
  std::string token_;
  bool allow_unauthenticated_;
};

}  // namespace tof::server
