#pragma once
// Server configuration: command-line flags (CLI11) with an optional JSON
// config file (--config) whose keys are the long flag names without the
// leading dashes ("max-in-flight": 8); flags given on the command line
// override the file. Unknown keys in the file are errors.

#include <cstddef>
#include <cstdint>
#include <string>

#include "tof/status.h"

namespace tof::server {

inline constexpr std::size_t kMebibyte = 1024 * 1024;

inline constexpr std::int64_t kInlineFrameSubpixelsAuto = -1;
inline constexpr std::size_t kDefaultInlineFrameSubpixels = 256 * 256;
// A 1024 x 1024 sensor's 65,536 macro-pixels at Cadzow's default 15
// iterations, so the default admits such a frame whole (seconds of one
// core; BM_Cadzow in docs/performance.md).
inline constexpr std::uint64_t kDefaultMaxCadzowPixelIterations = 65536 * 15;

struct ServerOptions {
  std::string listen = "127.0.0.1:50051";         // host:port; port 0 = any
  std::string metrics_listen = "127.0.0.1:9464";  // "" disables /metrics
  // dir:PATH, a postgresql:// URI or a libpq key-value DSN (see
  // calibration_store_factory.h). Resolved by ResolveCalibrationStore.
  std::string calibration_store;
  std::string calibration_store_file;  // a file holding the spec (a Secret)
  std::string token_file;              // bearer token for calibration writes
  // Resolved token: contents of token_file (trimmed), else $TOF_SERVER_TOKEN.
  std::string token;
  bool allow_unauthenticated_writes = false;
  std::string tls_cert;  // PEM server certificate chain
  std::string tls_key;   // PEM private key
  std::string
      tls_client_ca;     // PEM CA bundle; set -> clients must present a cert
  unsigned workers = 0;  // 0 = every core
  unsigned max_in_flight = 8;  // frames per stream read but not yet written
  // Reconstruct streams open at once; one more is refused with
  // RESOURCE_EXHAUSTED. 0 = DefaultMaxStreams(the memory limit).
  unsigned max_streams = 0;
  // Bytes of frames read but not yet answered, all streams together
  // (in_flight_budget.h); also sizes gRPC's buffer quota
  // (GrpcBufferQuotaBytes). 0 = DefaultMaxInFlightBytes(the memory limit).
  std::uint64_t max_in_flight_bytes = 0;
  // Seconds after which a connection gets GOAWAY (gRPC adds up to +-10 %
  // jitter), its RPCs then grace_period_s to end before it is closed, so
  // clients move to replicas added since. 0 = never.
  double max_connection_age_s = 0;
  // Set by ResolveAdmission when it derived a default: the memory limit and
  // the file it came from (memory_limit.h).
  std::uint64_t memory_limit_bytes = 0;
  std::string memory_limit_source;
  // Frames up to this many subpixels are reconstructed on the gRPC thread
  // that read them; larger ones on the worker pool. 0 = all on the pool;
  // kInlineFrameSubpixelsAuto: InlineFrameSubpixels() decides.
  std::int64_t inline_frame_subpixels = kInlineFrameSubpixelsAuto;
  std::size_t max_message_bytes = 64 * kMebibyte;
  // Cadzow denoising's work per frame, macro-pixels x iterations (each an
  // SVD per macro-pixel): a stream asking for more is refused at
  // configuration time. Reconstruction needs no token, so this bounds what
  // one request can cost. 0 = unlimited.
  std::uint64_t max_cadzow_pixel_iterations = kDefaultMaxCadzowPixelIterations;
  double grace_period_s = 10.0;
  std::string log_level = "info";   // trace|debug|info|warn|error
  std::string log_format = "text";  // text|json
  std::string config;  // the JSON file the values came from, if any
};

// The inline threshold in effect for a pool of `workers` threads: the
// option when set; for auto, kDefaultInlineFrameSubpixels with at most two
// workers, else 0. gRPC 1.51 runs callbacks on max(2, min(16, cores / 2))
// threads, so frames run there can use every worker's core only when there
// are at most two; with more, the pool's threads would sit idle.
std::size_t InlineFrameSubpixels(const ServerOptions& options,
                                 unsigned workers);

// Admission defaults for a process that may use `memory_limit_bytes`
// (memory_limit.h). Frames in flight get a quarter of it. Streams: one per
// 64 MiB of it, at least 4, so that with the default budget every open
// stream has room for one 1024 x 1024 four-tap float32 frame (16 MiB).
std::uint64_t DefaultMaxInFlightBytes(std::uint64_t memory_limit_bytes);
unsigned DefaultMaxStreams(std::uint64_t memory_limit_bytes);

// Sets max_in_flight_bytes and max_streams where they are 0 from the
// memory limit found under `root` (DetectMemoryLimit). Errors: a default is
// needed and no limit can be read (the message names both flags).
Status ResolveAdmission(ServerOptions* options, const std::string& root = "/");

// gRPC's own buffers (a grpc::ResourceQuota: transport reads, frames being
// received): the frame budget plus two largest messages, so that what the
// budget lets in, one frame past it (in_flight_budget.h rule (b)) and a
// stream's configuration are covered without gRPC shedding streams.
std::uint64_t GrpcBufferQuotaBytes(std::uint64_t max_in_flight_bytes,
                                   std::size_t max_message_bytes);

// What ParseServerOptions decided.
enum class ParseOutcome {
  kRun,   // options are valid; start the server
  kExit,  // --help or --version printed; exit with `exit_code`
};

struct ParsedOptions {
  ParseOutcome outcome = ParseOutcome::kRun;
  int exit_code = 0;
  ServerOptions options;
};

// Parses argv (CLI11); prints --help / errors itself, like CLI11's
// CLI11_PARSE. On a usage error returns kExit with a non-zero code.
// `version` is printed by --version.
ParsedOptions ParseServerOptions(int argc,
                                 const char* const* argv,
                                 const std::string& version);

// Reads the token from options.token_file (surrounding whitespace trimmed)
// or, if no file is given, from the environment variable TOF_SERVER_TOKEN.
// Errors: unreadable or empty file.
Status ResolveToken(ServerOptions* options);

inline constexpr char kCalibrationStoreEnvironmentVariable[] =
    "TOF_CALIBRATION_STORE";
inline constexpr char kDefaultCalibrationStore[] = "dir:./calibrations";

// Sets options->calibration_store from, in order: --calibration-store-file
// (its content, surrounding whitespace trimmed), --calibration-store, the
// environment variable TOF_CALIBRATION_STORE, kDefaultCalibrationStore.
// Errors: unreadable or empty file.
Status ResolveCalibrationStore(ServerOptions* options);

// Checks values CLI11 cannot (TLS files come in pairs, readable files).
Status ValidateServerOptions(const ServerOptions& options);

// Reads a whole file (TLS material, token). Errors name the path.
StatusOr<std::string> ReadTextFile(const std::string& path);

}  // namespace tof::server
