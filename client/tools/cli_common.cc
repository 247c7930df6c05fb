#include "cli_common.h"

#include <iostream>

namespace tof::client::cli {

void AddConnectionFlags(CLI::App* app, ConnectionFlags* flags) {
  app->add_option("--target", flags->channel.target,
                  "Server address host:port")
      ->capture_default_str();
  app->add_option("--tls-ca", flags->channel.tls_ca_file,
                  "PEM CA bundle: use TLS and verify the server with it")
      ->check(CLI::ExistingFile);
  app->add_option("--tls-cert", flags->channel.tls_cert_file,
                  "PEM client certificate for mTLS (with --tls-key)")
      ->check(CLI::ExistingFile);
  app->add_option("--tls-key", flags->channel.tls_key_file,
                  "PEM private key of --tls-cert")
      ->check(CLI::ExistingFile);
  app->add_option("--tls-server-name", flags->channel.tls_server_name,
                  "Name to verify in the server certificate (default: host)");
  app->add_option("--token-file", flags->token_file,
                  "File holding the bearer token for calibration writes "
                  "(default: env TOF_TOKEN)")
      ->check(CLI::ExistingFile);
  app->add_option("--deadline-s", flags->deadline_s,
                  "Deadline per call (whole stream for stream/replay), "
                  "seconds; 0 = command default")
      ->check(CLI::Range(0.0, 86400.0));
}

std::shared_ptr<grpc::Channel> ConnectOrPrint(const ConnectionFlags& flags) {
  StatusOr<std::shared_ptr<grpc::Channel>> channel =
      MakeChannel(flags.channel);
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
