#include "tof/server/auth.h"

#include <cstddef>

namespace tof::server {
namespace {

constexpr std::string_view kAuthorizationKey = "authorization";
constexpr std::string_view kBearerPrefix = "Bearer ";

bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  // Length is not secret; the contents are.
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  }
  return diff == 0;
}

}  // namespace

WriteAuthorizer::WriteAuthorizer(std::string token,
                                 bool allow_unauthenticated_writes)
    : token_(std::move(token)),
      allow_unauthenticated_(allow_unauthenticated_writes) {}

grpc::Status WriteAuthorizer::Check(
    const grpc::ServerContextBase& context) const {
  const auto& metadata = context.client_metadata();
  auto it = metadata.find(
      grpc::string_ref(kAuthorizationKey.data(), kAuthorizationKey.size()));
  if (it == metadata.end()) return CheckHeader(nullptr);
  const std::string value(it->second.data(), it->second.size());
  return CheckHeader(&value);
}

grpc::Status WriteAuthorizer::CheckHeader(
    const std::string* authorization) const {
  if (token_.empty()) {
    if (allow_unauthenticated_) return grpc::Status::OK;
    return grpc::Status(
        grpc::StatusCode::PERMISSION_DENIED,
        "calibration writes are disabled: the server has no token "
        "(--token-file or TOF_SERVER_TOKEN) and "
        "--allow-unauthenticated-writes is not set");
  }
  if (authorization == nullptr) {
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                        "calibration writes need metadata "
                        "'authorization: Bearer <token>'");
  }
  const std::string_view value(*authorization);
  if (value.substr(0, kBearerPrefix.size()) != kBearerPrefix) {
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                        "authorization metadata must be 'Bearer <token>'");
  }
  if (!ConstantTimeEquals(value.substr(kBearerPrefix.size()), token_)) {
    return grpc::Status(grpc::StatusCode::PERMISSION_DENIED,
                        "the bearer token is not valid for calibration writes");
  }
  return grpc::Status::OK;
}

}  // namespace tof::server
