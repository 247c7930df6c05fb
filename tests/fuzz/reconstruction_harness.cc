#include "reconstruction_harness.h"

#include <grpcpp/grpcpp.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "fuzz_input.h"
#include "fuzz_limits.h"
#include "synthetic_sweep.h"
#include "tof/frequency_plan.h"
#include "tof/server/calibration_service.h"
#include "tof/server/directory_calibration_store.h"
#include "tof/server/options.h"
#include "tof/server/raw_messages.h"
#include "tof/wire/array_codec.h"
#include "tof/worker_pool.h"

namespace tof::fuzz {
namespace {

bool Verbose() {
  static const bool verbose = std::getenv("TOF_FUZZ_VERBOSE") != nullptr;
  return verbose;
}

[[noreturn]] void Fail(const std::string& what) {
  tof::fuzz::FuzzFailure("reconstruction_harness", what);
}

// The SessionLimits tof_server.cc derives from a default ServerOptions.
server::SessionLimits ServerSessionLimits() {
  const server::ServerOptions options;
  server::SessionLimits limits;
  limits.max_in_flight = options.max_in_flight;
  limits.max_message_bytes = options.max_message_bytes;
  limits.max_cadzow_pixel_iterations = options.max_cadzow_pixel_iterations;
  return limits;
}

void PutSweepCalibration(server::CalibrationStore* store,
                         const FrequencyPlan& plan,
                         const std::string& id) {
  v1::Calibration calibration;
  grpc::Status built = server::CalibrationFromSweep(
      SyntheticSweepRequest(plan, id, 4 * plan.size() + 8), &calibration);
  if (!built.ok()) Fail("sweep " + id + ": " + built.error_message());
  grpc::Status put = store->Put(std::move(calibration), nullptr);
  if (!put.ok()) Fail("put " + id + ": " + put.error_message());
}

// Aborts unless `array` unpacks as `what` with exactly `expected` shape.
template <typename Unpack>
void CheckResultArray(const v1::Array& array,
                      const wire::Shape& expected,
                      const char* what,
                      Unpack unpack) {
  auto unpacked = unpack(array, what, static_cast<int>(expected.size()));
  if (!unpacked.ok())
    Fail(std::string("result ") + unpacked.status().message());
  if (unpacked->shape != expected) {
    Fail(std::string("result ") + what + ": shape " +
         wire::ShapeToString(unpacked->shape) + ", expected " +
         wire::ShapeToString(expected));
  }
}

}  // namespace

struct ReconstructionHarness::State {
  std::filesystem::path dir;
  std::unique_ptr<server::DirectoryCalibrationStore> store;
  WorkerPool pool{2};
  server::SessionLimits limits = ServerSessionLimits();
};

ReconstructionHarness& ReconstructionHarness::Get() {
  static ReconstructionHarness harness;
  return harness;
}

ReconstructionHarness::ReconstructionHarness()
    : state_(std::make_unique<State>()) {
  char dir_template[] = "/tmp/tof-fuzz-store-XXXXXX";
  if (mkdtemp(dir_template) == nullptr) Fail("mkdtemp failed");
  state_->dir = dir_template;
  server::DirectoryCalibrationStore::Options options;
  options.rescan_interval = std::chrono::milliseconds(0);
  grpc::Status opened = server::DirectoryCalibrationStore::Open(
      state_->dir.string(), options, &state_->store);
  if (!opened.ok()) Fail("store: " + opened.error_message());
  PutSweepCalibration(
      state_->store.get(), FrequencyPlan::Default(), kDefaultPlanCalibrationId);
  StatusOr<FrequencyPlan> small = FrequencyPlan::FirstHarmonics(4);
  if (!small.ok()) Fail("plan: " + small.status().message());
  PutSweepCalibration(state_->store.get(), *small, kSmallPlanCalibrationId);
  server::ServerOptions defaults;
  inline_subpixels_ =
      server::InlineFrameSubpixels(defaults, state_->pool.size());
}

ReconstructionHarness::~ReconstructionHarness() {
  state_->store.reset();
  std::error_code ignored;
  std::filesystem::remove_all(state_->dir, ignored);
}

std::string ReconstructionHarness::Parse(
    std::string_view bytes,
    std::string_view type_name,
    google::protobuf::Message* message) const {
  grpc::Slice slice(bytes.data(), bytes.size());
  grpc::ByteBuffer buffer(&slice, 1);
  return server::ParseRequest(&buffer, type_name, message);
}

grpc::Status ReconstructionHarness::Open(const v1::StreamConfig& config,
                                         server::Session* session) const {
  grpc::Status opened =
      server::OpenSession(config, *state_->store, state_->limits, session);
  if (Verbose()) {
    std::fprintf(stderr,
                 "harness: open: %s%s\n",
                 opened.ok() ? "OK" : opened.error_message().c_str(),
                 opened.ok() && !WithinFuzzCaps(*session)
                     ? " (over the fuzz caps: frames not run)"
                     : "");
  }
  return opened;
}

bool ReconstructionHarness::WithinFuzzCaps(const server::Session& session) {
  const auto& s = session.settings;
  const std::int64_t subpixels =
      static_cast<std::int64_t>(s.geometry.rows) * s.geometry.cols;
  const std::int64_t macro_pixels =
      static_cast<std::int64_t>(s.macro_rows()) * s.macro_cols();
  if (subpixels > kMaxFuzzSubpixels || macro_pixels > kMaxFuzzMacroPixels) {
    return false;
  }
  for (Refinement r : s.pipeline.refinements) {
    if (r == Refinement::kCadzow &&
        macro_pixels * s.pipeline.cadzow_iterations >
            kMaxFuzzCadzowPixelIterations) {
      return false;
    }
  }
  return true;
}

void ReconstructionHarness::Run(const server::Session& session,
                                const v1::RawFrame& frame,
                                bool on_pool) const {
  v1::DepthResult result;
  const server::Clock::time_point now = server::Clock::now();
  server::ProcessFrame(session,
                       frame,
                       on_pool ? &state_->pool : nullptr,
                       /*metrics=*/nullptr,
                       now,
                       now,
                       /*cancellation=*/nullptr,
                       &result);
  if (Verbose()) {
    std::fprintf(stderr,
                 "harness: frame %llu: status %d %s\n",
                 static_cast<unsigned long long>(frame.frame_id()),
                 result.status_code(),
                 result.error_message().c_str());
  }
  if (result.status_code() != 0) {
    if (result.error_message().empty()) Fail("error result without a message");
  } else {
    const auto& s = session.settings;
    const wire::Shape plane = {static_cast<std::uint64_t>(s.macro_rows()),
                               static_cast<std::uint64_t>(s.macro_cols())};
    const wire::Shape paths = {
        static_cast<std::uint64_t>(s.pipeline.max_paths), plane[0], plane[1]};
    CheckResultArray(result.depth_m(), paths, "depth_m", wire::UnpackFloat32);
    CheckResultArray(
        result.amplitude(), paths, "amplitude", wire::UnpackFloat32);
    CheckResultArray(
        result.path_count(), plane, "path_count", wire::UnpackUint8);
    CheckResultArray(result.quality(), plane, "quality", wire::UnpackFloat32);
  }
  grpc::ByteBuffer response;
  grpc::Status serialized = server::SerializeResponse(result, &response);
  if (!serialized.ok()) Fail("serialize: " + serialized.error_message());
}

}  // namespace tof::fuzz
