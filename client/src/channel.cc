#include "tof/client/channel.h"

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "tof/client/target_policy.h"
#include "tof/wire/enums.h"

namespace tof::client {
namespace {

std::string GrpcCodeName(grpc::StatusCode code) {
  return std::string(
      wire::GrpcCodeName(static_cast<int>(code)).value_or("UNKNOWN_CODE"));
}

std::string Trim(std::string s) {
  const char* kSpace = " \t\r\n";
  const auto begin = s.find_first_not_of(kSpace);
  if (begin == std::string::npos) return "";
  const auto end = s.find_last_not_of(kSpace);
  return s.substr(begin, end - begin + 1);
}

}  // namespace

StatusOr<std::string> ReadFileToString(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return InvalidArgument("cannot read '" + path +
                           "': " + std::strerror(errno));
  }
  std::ostringstream contents;
  contents << in.rdbuf();
  if (in.bad()) return InvalidArgument("error reading '" + path + "'");
  return contents.str();
}

std::string EffectiveLbPolicy(const ChannelOptions& options) {
  if (!options.lb_policy.empty()) return options.lb_policy;
  const bool several = options.target.find(',') != std::string::npos ||
                       options.target.starts_with("dns:");
  return several ? "round_robin" : "pick_first";
}

StatusOr<std::shared_ptr<grpc::Channel>> MakeChannel(
    const ChannelOptions& options) {
  if (options.target.empty()) return InvalidArgument("--target is empty");
  if (!options.target.starts_with("unix:")) {
    StatusOr<std::vector<HostPort>> parsed =
        ParseTargetAddresses(options.target);
    if (!parsed.ok()) {
      return InvalidArgument("--target: " + parsed.status().message());
    }
  }
  const std::string lb = EffectiveLbPolicy(options);
  if (lb != "round_robin" && lb != "pick_first") {
    return InvalidArgument("--lb: '" + lb +
                           "' is not round_robin or pick_first");
  }
  if (options.keepalive_time_s < 0 || options.keepalive_timeout_s < 0) {
    return InvalidArgument("--keepalive-s: must not be negative");
  }
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(kMaxClientMessageBytes);
  args.SetMaxSendMessageSize(kMaxClientMessageBytes);
  args.SetLoadBalancingPolicyName(lb);
  if (options.keepalive_time_s > 0) {
    args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS,
                static_cast<int>(1000 * options.keepalive_time_s));
    args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS,
                static_cast<int>(1000 * options.keepalive_timeout_s));
  }
  // A replica that restarts is dialled again soon, not after gRPC's default
  // backoff of up to 120 s.
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 1000);
  const bool tls = !options.tls_ca_file.empty();
  const bool has_cert = !options.tls_cert_file.empty();
  const bool has_key = !options.tls_key_file.empty();
  if (has_cert != has_key) {
    return InvalidArgument(
        "--tls-cert and --tls-key go together (client certificate for mTLS)");
  }
  if (has_cert && !tls) {
    return InvalidArgument(
        "--tls-cert/--tls-key need --tls-ca (the CA that signed the server)");
  }
  if (!tls) {
    return grpc::CreateCustomChannel(
        options.target, grpc::InsecureChannelCredentials(), args);
  }
  grpc::SslCredentialsOptions ssl;
  StatusOr<std::string> ca = ReadFileToString(options.tls_ca_file);
  if (!ca.ok()) return ca.status();
  ssl.pem_root_certs = std::move(*ca);
  if (has_cert) {
    StatusOr<std::string> cert = ReadFileToString(options.tls_cert_file);
    if (!cert.ok()) return cert.status();
    StatusOr<std::string> key = ReadFileToString(options.tls_key_file);
    if (!key.ok()) return key.status();
    ssl.pem_cert_chain = std::move(*cert);
    ssl.pem_private_key = std::move(*key);
  }
  if (!options.tls_server_name.empty()) {
    args.SetSslTargetNameOverride(options.tls_server_name);
  }
  return grpc::CreateCustomChannel(
      options.target, grpc::SslCredentials(ssl), args);
}

StatusOr<std::string> LoadBearerToken(const std::string& token_file) {
  std::string token;
  std::string source;
  if (!token_file.empty()) {
    StatusOr<std::string> contents = ReadFileToString(token_file);
    if (!contents.ok()) return contents.status();
    token = Trim(std::move(*contents));
    source = "token file '" + token_file + "'";
    if (token.empty()) return InvalidArgument(source + " is empty");
  } else if (const char* env = std::getenv("TOF_TOKEN")) {
    token = Trim(env);
    source = "TOF_TOKEN";
  }
  for (char ch : token) {
    if (static_cast<unsigned char>(ch) <= 0x20 || ch == 0x7f) {
      return InvalidArgument(source +
                             " holds whitespace or control characters inside "
                             "the token");
    }
  }
  return token;
}

void AddBearerToken(const std::string& token, grpc::ClientContext* context) {
  if (!token.empty()) context->AddMetadata("authorization", "Bearer " + token);
}

void SetDeadline(double seconds, grpc::ClientContext* context) {
  if (seconds > 0) {
    context->set_deadline(
        std::chrono::system_clock::now() +
        std::chrono::duration_cast<std::chrono::system_clock::duration>(
            std::chrono::duration<double>(seconds)));
  }
}

std::string GrpcStatusToString(const grpc::Status& status) {
  std::string out = GrpcCodeName(status.error_code());
  if (!status.error_message().empty()) out += ": " + status.error_message();
  return out;
}

}  // namespace tof::client
