#pragma once
// How the client CLIs reach a server: a gRPC channel (plaintext, TLS or
// mTLS) plus the bearer token that calibration writes need.

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "tof/status.h"

namespace tof::client {

// Largest message the client accepts (depth results of big frames exceed
// gRPC's 4 MiB default).
inline constexpr int kMaxClientMessageBytes = 256 << 20;

struct ChannelOptions {
  // host:port, [v6]:port (optionally dns:/// ipv4: ipv6: prefixed), a list
  // "ipv4:host:p1,host:p2" (or ipv6: with [v6]:port entries), or unix:path.
  std::string target = "127.0.0.1:50051";
  // "round_robin" (each new call, and so each stream, to the next ready
  // server; a stream stays on its server), "pick_first", or "" = round_robin
  // for a list or a dns: target (a headless Service's replicas), else
  // pick_first.
  std::string lb_policy;
  // HTTP/2 keepalive pings while calls are open, so a server that vanished
  // without closing the connection is found: interval and how long a ping
  // may stay unanswered, s. 0 = gRPC's default (no pings).
  double keepalive_time_s = 20;
  double keepalive_timeout_s = 10;
  // TLS: with tls_ca_file set the channel is TLS and verifies the server
  // against that CA bundle; tls_cert_file + tls_key_file (both or neither)
  // add a client certificate (mTLS). All empty = plaintext.
  std::string tls_ca_file;
  std::string tls_cert_file;
  std::string tls_key_file;
  // Overrides the name checked against the server certificate (tests with
  // a certificate for "localhost" dialled by IP address). Empty = host.
  std::string tls_server_name;
};

// The load-balancing policy MakeChannel uses for `options`.
std::string EffectiveLbPolicy(const ChannelOptions& options);

// Builds the channel. Errors: a malformed target, an unknown lb_policy,
// unreadable PEM files (names the file), a client certificate without its key
// or the reverse, cert/key without a CA.
StatusOr<std::shared_ptr<grpc::Channel>> MakeChannel(
    const ChannelOptions& options);

// The bearer token for calibration writes: the trimmed contents of
// `token_file` when given, else of the environment variable TOF_TOKEN, else
// "". Errors: unreadable or empty token file, a token with whitespace or
// control characters inside.
StatusOr<std::string> LoadBearerToken(const std::string& token_file);

// Adds "authorization: Bearer <token>" to `context` (no-op for "").
void AddBearerToken(const std::string& token, grpc::ClientContext* context);

// Sets a deadline `seconds` from now when seconds > 0.
void SetDeadline(double seconds, grpc::ClientContext* context);

// Reads a whole file. Errors name the file.
StatusOr<std::string> ReadFileToString(const std::string& path);

// "UNAVAILABLE: failed to connect ..." for printing.
std::string GrpcStatusToString(const grpc::Status& status);

}  // namespace tof::client
