#include "tof/server/options.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tof/server/memory_limit.h"

namespace tof::server {
namespace {

constexpr const char* kTokenEnvironmentVariable = "TOF_SERVER_TOKEN";

// CLI11 config reader for JSON: a flat object whose keys are long option
// names; values may be strings, numbers, booleans or arrays of those.
class JsonConfig final : public CLI::Config {
 public:
  std::string to_config(const CLI::App* app,
                        bool default_also,
                        bool,
                        std::string) const override {
    nlohmann::json j = nlohmann::json::object();
    for (const CLI::Option* opt : app->get_options({})) {
      if (opt->get_lnames().empty() || !opt->get_configurable()) continue;
      const std::string name = opt->get_lnames()[0];
      if (opt->count() > 0) {
        j[name] = opt->as<std::string>();
      } else if (default_also && !opt->get_default_str().empty()) {
        j[name] = opt->get_default_str();
      }
    }
    return j.dump(2);
  }

  std::vector<CLI::ConfigItem> from_config(std::istream& input) const override {
    nlohmann::json j;
    try {
      input >> j;
    } catch (const nlohmann::json::exception& e) {
      throw CLI::FileError(std::string("config file is not valid JSON: ") +
                           e.what());
    }
    if (!j.is_object()) {
      throw CLI::FileError("config file must hold a JSON object");
    }
    std::vector<CLI::ConfigItem> items;
    for (const auto& entry : j.items()) {
      // Named, not structured bindings: clang 14 cannot capture those.
      const std::string& key = entry.key();
      const nlohmann::json& value = entry.value();
      CLI::ConfigItem item;
      item.name = key;
      for (char& c : item.name) {
        if (c == '_') c = '-';
      }
      const auto add = [&](const nlohmann::json& v) {
        if (v.is_string()) {
          item.inputs.push_back(v.get<std::string>());
        } else if (v.is_boolean()) {
          item.inputs.push_back(v.get<bool>() ? "true" : "false");
        } else if (v.is_number()) {
          item.inputs.push_back(v.dump());
        } else {
          throw CLI::FileError("config key \"" + key +
                               "\": expected a string, number or boolean");
        }
      };
      if (value.is_array()) {
        for (const auto& v : value) add(v);
      } else {
        add(value);
      }
      items.push_back(std::move(item));
    }
    return items;
  }
};

std::string Trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

}  // namespace

StatusOr<std::string> ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return InvalidArgument(path + ": cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return InvalidArgument(path + ": read error");
  return ss.str();
}

ParsedOptions ParseServerOptions(int argc,
                                 const char* const* argv,
                                 const std::string& version) {
  ParsedOptions parsed;
  ServerOptions& o = parsed.options;
  CLI::App app{
      "tof-server: gRPC reconstruction service for single-shot multifrequency "
      "time-of-flight cameras.\n"
      "Services: tof.v1.Reconstruction (Reconstruct stream, ReconstructFrame), "
      "tof.v1.CalibrationService, grpc.health.v1.Health, server reflection.\n"
      "Metrics in Prometheus text format at http://<metrics-listen>/metrics.",
      "tof-server"};
  app.option_defaults()->always_capture_default();
  app.config_formatter(std::make_shared<JsonConfig>());
  app.set_config("--config",
                 "",
                 "JSON file with the same keys as the long flags (without "
                 "dashes), e.g. {\"listen\": \"0.0.0.0:50051\", "
                 "\"max-in-flight\": 16}; flags given on the command line "
                 "override it");
  app.set_version_flag("--version", version);
  app.allow_config_extras(CLI::config_extras_mode::error);

  app.add_option("--listen",
                 o.listen,
                 "gRPC listen address host:port (port 0 picks a free port)");
  app.add_option("--metrics-listen",
                 o.metrics_listen,
                 "Prometheus /metrics listen address host:port; empty "
                 "disables the endpoint");
  CLI::Option* store = app.add_option(
      "--calibration-store",
      o.calibration_store,
      "where calibrations live: dir:PATH (a directory, created if missing; "
      "processes on one machine may share it) or a PostgreSQL connection "
      "string, postgresql://user@host:port/dbname?sslmode=verify-full or "
      "\"host=... dbname=...\" (every replica shares it; the schema is "
      "created at start-up). Put no password here: libpq reads PGPASSWORD, "
      "PGPASSFILE or passfile=. Default: environment variable "
      "TOF_CALIBRATION_STORE, else dir:./calibrations");
  app.add_option("--calibration-store-file",
                 o.calibration_store_file,
                 "file holding the --calibration-store value (e.g. a mounted "
                 "Secret with the DSN)")
      ->excludes(store);
  app.add_option("--token-file",
                 o.token_file,
                 "file holding the bearer token that calibration writes "
                 "(put, delete, build-from-sweep) must present as "
                 "'authorization: Bearer <token>'; default: environment "
                 "variable TOF_SERVER_TOKEN");
  app.add_flag("--allow-unauthenticated-writes",
               o.allow_unauthenticated_writes,
               "accept calibration writes without a token when no token is "
               "configured (otherwise they get PERMISSION_DENIED)");
  app.add_option("--tls-cert",
                 o.tls_cert,
                 "PEM server certificate chain; enables TLS (needs --tls-key)");
  app.add_option("--tls-key", o.tls_key, "PEM private key of --tls-cert");
  app.add_option("--tls-client-ca",
                 o.tls_client_ca,
                 "PEM CA bundle; when given, clients must present a "
                 "certificate signed by it (mutual TLS)");
  app.add_option("--workers",
                 o.workers,
                 "worker threads for frame reconstruction; 0 = every core")
      ->check(CLI::Range(0u, 4096u));
  app.add_option("--max-in-flight",
                 o.max_in_flight,
                 "frames per stream read but not yet answered; the server "
                 "stops reading a stream when it is full (a stream may ask "
                 "for fewer)")
      ->check(CLI::Range(1u, 1024u));
  app.add_option("--max-streams",
                 o.max_streams,
                 "Reconstruct streams open at once, all clients; one more is "
                 "refused with RESOURCE_EXHAUSTED; 0 = one per 64 MiB of the "
                 "memory limit (the cgroup's, else the machine's RAM), at "
                 "least 4")
      ->check(CLI::Range(0u, 1000000u));
  app.add_option("--max-in-flight-bytes",
                 o.max_in_flight_bytes,
                 "bytes of frames read but not yet answered, all streams "
                 "together (each frame's request size until its result is "
                 "written); when full the server stops reading and HTTP/2 "
                 "flow control holds clients back; a frame larger than it "
                 "still passes when nothing else is in flight; also sizes "
                 "gRPC's buffer quota; 0 = a quarter of the memory limit")
      ->check(CLI::Range(std::uint64_t{0}, std::uint64_t{1} << 50));
  app.add_option("--max-connection-age-s",
                 o.max_connection_age_s,
                 "connections older than this get GOAWAY (gRPC adds +-10 % "
                 "jitter) and --grace-period-s for their RPCs, then close, "
                 "so long-lived clients move to replicas added since; 0 = "
                 "never")
      ->check(CLI::Range(0.0, 1e7));
  app.add_option("--inline-frame-subpixels",
                 o.inline_frame_subpixels,
                 "frames of at most this many subpixels (rows x cols) are "
                 "reconstructed in one piece on the gRPC thread that read "
                 "them (no hand-off to the workers: the small-frame fast "
                 "path); larger ones are split over the --workers pool; 0 = "
                 "every frame on the pool; -1 = auto: 65536 with at most 2 "
                 "workers, else 0 (gRPC's callback threads, "
                 "max(2, min(16, cores / 2)), cannot use more cores)")
      ->check(CLI::Range(std::int64_t{-1}, std::int64_t{1} << 40));
  app.add_option("--max-message-bytes",
                 o.max_message_bytes,
                 "largest gRPC message accepted or sent, bytes; larger "
                 "requests get RESOURCE_EXHAUSTED (a 1024x1024 four-tap "
                 "float32 frame is 16 MiB)")
      ->check(CLI::Range(std::size_t{4096}, std::size_t{2047} * kMebibyte));
  app.add_option("--max-cadzow-pixel-iterations",
                 o.max_cadzow_pixel_iterations,
                 "largest Cadzow denoising work per frame a stream may ask "
                 "for, macro-pixels x cadzow_iterations (one SVD each); "
                 "larger requests are refused at configuration time; 0 = "
                 "unlimited")
      ->check(CLI::Range(std::uint64_t{0}, std::uint64_t{1} << 50));
  app.add_option("--grace-period-s",
                 o.grace_period_s,
                 "on SIGTERM/SIGINT: seconds in-flight RPCs get to finish "
                 "before they are cancelled")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--log-level", o.log_level, "log level")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  app.add_option("--log-format",
                 o.log_format,
                 "log format: text (human) or json (one object per line)")
      ->check(CLI::IsMember({"text", "json"}));

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    parsed.outcome = ParseOutcome::kExit;
    parsed.exit_code = app.exit(e);
    return parsed;
  }
  if (CLI::Option* config = app.get_config_ptr(); config && config->count()) {
    o.config = config->as<std::string>();
  }
  return parsed;
}

Status ResolveToken(ServerOptions* options) {
  if (!options->token_file.empty()) {
    StatusOr<std::string> text = ReadTextFile(options->token_file);
    if (!text.ok())
      return InvalidArgument("--token-file: " + text.status().message());
    options->token = Trim(*text);
    if (options->token.empty()) {
      return InvalidArgument("--token-file: " + options->token_file +
                             " is empty");
    }
    return Status::Ok();
  }
  if (const char* env = std::getenv(kTokenEnvironmentVariable)) {
    options->token = Trim(env);
  }
  return Status::Ok();
}

Status ResolveCalibrationStore(ServerOptions* options) {
  if (!options->calibration_store_file.empty()) {
    StatusOr<std::string> text = ReadTextFile(options->calibration_store_file);
    if (!text.ok()) {
      return InvalidArgument("--calibration-store-file: " +
                             text.status().message());
    }
    options->calibration_store = Trim(*text);
    if (options->calibration_store.empty()) {
      return InvalidArgument("--calibration-store-file: " +
                             options->calibration_store_file + " is empty");
    }
    return Status::Ok();
  }
  if (!options->calibration_store.empty()) return Status::Ok();
  const char* env = std::getenv(kCalibrationStoreEnvironmentVariable);
  options->calibration_store = env != nullptr && !Trim(env).empty()
                                   ? Trim(env)
                                   : kDefaultCalibrationStore;
  return Status::Ok();
}

std::size_t InlineFrameSubpixels(const ServerOptions& options,
                                 unsigned workers) {
  if (options.inline_frame_subpixels != kInlineFrameSubpixelsAuto) {
    return static_cast<std::size_t>(
        std::max<std::int64_t>(0, options.inline_frame_subpixels));
  }
  return workers <= 2 ? kDefaultInlineFrameSubpixels : 0;
}

std::uint64_t DefaultMaxInFlightBytes(std::uint64_t memory_limit_bytes) {
  return std::max<std::uint64_t>(1, memory_limit_bytes / 4);
}

unsigned DefaultMaxStreams(std::uint64_t memory_limit_bytes) {
  constexpr std::uint64_t kBytesPerStream = 64 * kMebibyte;
  return static_cast<unsigned>(std::clamp<std::uint64_t>(
      memory_limit_bytes / kBytesPerStream, 4, 1000000));
}

Status ResolveAdmission(ServerOptions* options, const std::string& root) {
  if (options->max_in_flight_bytes != 0 && options->max_streams != 0) {
    return Status::Ok();
  }
  StatusOr<MemoryLimit> limit = DetectMemoryLimit(root);
  if (!limit.ok()) {
    return InvalidArgument(
        "--max-in-flight-bytes, --max-streams: no default "
        "without a " +
        limit.status().message());
  }
  if (options->max_in_flight_bytes == 0) {
    options->max_in_flight_bytes = DefaultMaxInFlightBytes(limit->bytes);
  }
  if (options->max_streams == 0) {
    options->max_streams = DefaultMaxStreams(limit->bytes);
  }
  options->memory_limit_bytes = limit->bytes;
  options->memory_limit_source = limit->source;
  return Status::Ok();
}

std::uint64_t GrpcBufferQuotaBytes(std::uint64_t max_in_flight_bytes,
                                   std::size_t max_message_bytes) {
  return max_in_flight_bytes +
         2 * static_cast<std::uint64_t>(max_message_bytes);
}

Status ValidateServerOptions(const ServerOptions& o) {
  if (o.listen.empty()) return InvalidArgument("--listen: empty address");
  if (o.tls_cert.empty() != o.tls_key.empty()) {
    return InvalidArgument("--tls-cert and --tls-key must be given together");
  }
  if (!o.tls_client_ca.empty() && o.tls_cert.empty()) {
    return InvalidArgument("--tls-client-ca needs --tls-cert and --tls-key");
  }
  for (const auto& [flag, path] :
       {std::pair{"--tls-cert", &o.tls_cert},
        std::pair{"--tls-key", &o.tls_key},
        std::pair{"--tls-client-ca", &o.tls_client_ca}}) {
    if (path->empty()) continue;
    StatusOr<std::string> text = ReadTextFile(*path);
    if (!text.ok())
      return InvalidArgument(std::string(flag) + ": " +
                             text.status().message());
  }
  return Status::Ok();
}

}  // namespace tof::server
