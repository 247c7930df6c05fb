#include "cli_common.h"

#include <iostream>

namespace tof::client::cli {

void AddConnectionFlags(CLI::App* app, ConnectionFlags* flags) {
  app->add_option("--target",
                  flags->channel.target,
                  "Server address host:port, dns:///name:port (every address "
                  "the name resolves to, e.g. a headless Service), or a list "
                  "ipv4:host:port1,host:port2")
      ->capture_default_str();
  app->add_option("--lb",
                  flags->channel.lb_policy,
                  "Load balancing over the target's addresses: round_robin "
                  "(each stream to the next ready server) or pick_first; "
                  "default round_robin for a list or dns: target")
      ->check(CLI::IsMember({"round_robin", "pick_first"}));
  app->add_option("--keepalive-s",
                  flags->channel.keepalive_time_s,
                  "HTTP/2 keepalive ping interval while calls are open, s, so "
                  "a vanished server is noticed (a ping unanswered for half "
                  "this long fails the connection); 0 = no pings")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app->add_option("--max-reconnects",
                  flags->failover.max_reconnects,
                  "Failover per stream: when a server goes away (UNAVAILABLE, "
                  "a draining or full server), open a new stream up to this "
                  "many times and re-send the frames it did not answer; 0 = "
                  "off")
      ->check(CLI::Range(0u, 1000u))
      ->capture_default_str();
  app->add_option("--reconnect-backoff-s",
                  flags->failover.initial_backoff_s,
                  "First failover backoff, s (doubling per attempt without a "
                  "result, at most 2 s, jittered)")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  app->add_option("--tls-ca",
                  flags->channel.tls_ca_file,
                  "PEM CA bundle: use TLS and verify the server with it")
      ->check(CLI::ExistingFile);
  app->add_option("--tls-cert",
                  flags->channel.tls_cert_file,
                  "PEM client certificate for mTLS (with --tls-key)")
      ->check(CLI::ExistingFile);
  app->add_option("--tls-key",
                  flags->channel.tls_key_file,
                  "PEM private key of --tls-cert")
      ->check(CLI::ExistingFile);
  app->add_option("--tls-server-name",
                  flags->channel.tls_server_name,
                  "Name to verify in the server certificate (default: host)");
  app->add_option("--token-file",
                  flags->token_file,
                  "File holding the bearer token for calibration writes "
                  "(default: env TOF_TOKEN)")
      ->check(CLI::ExistingFile);
  app->add_option("--deadline-s",
                  flags->deadline_s,
                  "Deadline per call (whole stream for stream/replay), "
                  "seconds; 0 = command default")
      ->check(CLI::Range(0.0, 86400.0));
}

std::shared_ptr<grpc::Channel> ConnectOrPrint(const ConnectionFlags& flags) {
  ChannelOptions channel_options = flags.channel;
  channel_options.keepalive_timeout_s = flags.channel.keepalive_time_s / 2;
  StatusOr<std::shared_ptr<grpc::Channel>> channel =
      MakeChannel(channel_options);
  if (!channel.ok()) {
    PrintError(channel.status());
    return nullptr;
  }
  return *channel;
}

double EffectiveDeadline(const ConnectionFlags& flags, double fallback_s) {
  return flags.deadline_s > 0 ? flags.deadline_s : fallback_s;
}

namespace {
const char* program_name = "tof-client";
}  // namespace

void SetProgramName(const char* name) { program_name = name; }

void PrintError(const std::string& message) {
  std::cerr << program_name << ": " << message << "\n";
}

}  // namespace tof::client::cli
