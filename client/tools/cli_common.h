#pragma once
// Flags and helpers shared by the tof-client subcommands.

#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "tof/client/channel.h"
#include "tof/client/stream_runner.h"
#include "tof/status.h"

namespace tof::client::cli {

// Process exit codes of tof-client.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;   // the server or the run failed
inline constexpr int kExitBadInput = 2;  // flags, files or data are wrong

struct ConnectionFlags {
  ChannelOptions channel;
  FailoverOptions failover{.max_reconnects = 8};
  std::string token_file;
  double deadline_s = 0;  // 0 = the command's default
};

// --target, --lb, --keepalive-s, --max-reconnects, --reconnect-backoff-s,
// --tls-ca, --tls-cert, --tls-key, --tls-server-name, --token-file,
// --deadline-s on `app` (inherited by subcommands through `fallthrough`).
void AddConnectionFlags(CLI::App* app, ConnectionFlags* flags);

// The channel, or prints the error and returns null.
std::shared_ptr<grpc::Channel> ConnectOrPrint(const ConnectionFlags& flags);

// deadline_s when set (> 0), else `fallback_s`.
double EffectiveDeadline(const ConnectionFlags& flags, double fallback_s);

// Name printed before error messages ("tof-client" unless changed).
void SetProgramName(const char* name);

// "<program>: <message>" on stderr.
void PrintError(const std::string& message);
inline void PrintError(const Status& status) { PrintError(status.ToString()); }

}  // namespace tof::client::cli
