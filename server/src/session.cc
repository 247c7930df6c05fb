#include "tof/server/session.h"

#include <algorithm>
#include <string>

#include "tof/server/grpc_status.h"
#include "tof/wire/depth_result_codec.h"
#include "tof/wire/enums.h"
#include "tof/wire/raw_frame_codec.h"

namespace tof::server {
namespace {

double Seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

std::string Mebibytes(std::size_t bytes) {
  const double mib = static_cast<double>(bytes) / (1024.0 * 1024.0);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f MiB", mib);
  return buf;
}

// Room for the non-array fields and protobuf framing of a message.
constexpr std::size_t kMessageOverheadBytes = 4096;

}  // namespace

std::size_t ResultBytes(const wire::StreamSettings& s) {
  const std::size_t plane = static_cast<std::size_t>(s.macro_rows()) *
                            static_cast<std::size_t>(s.macro_cols());
  const std::size_t paths = static_cast<std::size_t>(s.pipeline.max_paths);
  // depth + amplitude (float32 per path), path count (uint8), quality
  // (float32).
  return plane * (paths * 2 * sizeof(float) + 1 + sizeof(float));
}

grpc::Status OpenSession(const v1::StreamConfig& config,
                         const CalibrationStore& store,
                         const SessionLimits& limits,
                         Session* session) {
  StatusOr<wire::StreamSettings> settings =
      wire::StreamSettingsFromProto(config);
  if (!settings.ok()) return ToGrpcStatus(settings.status());
  Session s;
  s.settings = std::move(settings).value();
  const std::size_t frame_bytes =
      s.settings.geometry.sample_count() * sizeof(float);
  s.frame_request_bytes = frame_bytes + kMessageOverheadBytes;

  if (limits.max_message_bytes > 0) {
    const std::size_t result_bytes = ResultBytes(s.settings);
    const std::size_t largest = std::max(frame_bytes, result_bytes);
    if (largest + kMessageOverheadBytes > limits.max_message_bytes) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                          "config.sensor: a " +
                              std::to_string(s.settings.geometry.rows) + "x" +
                              std::to_string(s.settings.geometry.cols) +
                              " frame needs " + Mebibytes(frame_bytes) +
                              " and its result " + Mebibytes(result_bytes) +
                              ", more than the server's max message size of " +
                              Mebibytes(limits.max_message_bytes));
    }
  }

  const auto& refinements = s.settings.pipeline.refinements;
  if (limits.max_cadzow_pixel_iterations > 0 &&
      std::find(refinements.begin(), refinements.end(), Refinement::kCadzow) !=
          refinements.end()) {
    const std::uint64_t work =
        static_cast<std::uint64_t>(s.settings.macro_rows()) *
        static_cast<std::uint64_t>(s.settings.macro_cols()) *
        static_cast<std::uint64_t>(s.settings.pipeline.cadzow_iterations);
    if (work > limits.max_cadzow_pixel_iterations) {
      return grpc::Status(
          grpc::StatusCode::INVALID_ARGUMENT,
          "config.cadzow_iterations: " +
              std::to_string(s.settings.pipeline.cadzow_iterations) +
              " iterations on " +
              std::to_string(s.settings.macro_rows() *
                             s.settings.macro_cols()) +
              " macro-pixels are " + std::to_string(work) +
              " pixel-iterations per frame, more than this server's limit of " +
              std::to_string(limits.max_cadzow_pixel_iterations) +
              " (--max-cadzow-pixel-iterations)");
    }
  }
  // Only a refinement that needs one uses (and results name) a calibration;
  // an id set without one is not looked up.
  if (!s.settings.calibration_id.empty() && s.settings.needs_calibration()) {
    CalibrationStore::Entry entry;
    grpc::Status found = store.Get(
        s.settings.calibration_id, s.settings.calibration_version, &entry);
    if (!found.ok()) {
      return grpc::Status(found.error_code(),
                          "config.calibration_id: " + found.error_message());
    }
    s.calibration = entry.data;
  }
  StatusOr<std::unique_ptr<Pipeline>> pipeline =
      Pipeline::Create(s.settings.pipeline, s.calibration);
  if (!pipeline.ok()) {
    return grpc::Status(ToGrpcCode(pipeline.status().code()),
                        "config: " + pipeline.status().message());
  }
  s.pipeline = std::shared_ptr<const Pipeline>(std::move(pipeline).value());
  const unsigned requested = s.settings.max_in_flight == 0
                                 ? limits.max_in_flight
                                 : s.settings.max_in_flight;
  s.max_in_flight = std::max(1u, std::min(requested, limits.max_in_flight));
  *session = std::move(s);
  return grpc::Status::OK;
}

void ProcessFrame(const Session& session,
                  const v1::RawFrame& frame,
                  WorkerPool* pool,
                  Metrics* metrics,
                  Clock::time_point received,
                  Clock::time_point started,
                  const Cancellation* cancellation,
                  v1::DepthResult* out) {
  out->set_frame_id(frame.frame_id());
  out->set_capture_time_ns(frame.capture_time_ns());
  if (session.calibration) {
    out->set_calibration_id(session.calibration->id);
    out->set_calibration_version(
        static_cast<std::uint32_t>(session.calibration->version));
  }
  const PipelineConfig& config = session.pipeline->config();
  out->set_method(wire::MethodToProto(config.method));
  for (Refinement r : config.refinements) {
    out->add_refinements(wire::RefinementToProto(r));
  }

  StageTimings stages;
  Status status = Status::Ok();
  StatusOr<wire::DecodedRawFrame> decoded =
      wire::RawFrameFromProto(frame, session.settings.geometry);
  if (!decoded.ok()) {
    status = decoded.status();
  } else {
    DepthMaps maps;
    status = session.pipeline->Run(
        decoded->view(), pool, &maps, &stages, cancellation);
    if (status.ok()) status = wire::DepthMapsToProto(maps, out);
  }
  const Clock::time_point finished = Clock::now();
  const double queue_wait = Seconds(started - received);
  const double total = Seconds(finished - received);
  wire::StageTimingsToProto(stages, queue_wait, total, out->mutable_timings());
  if (!status.ok()) {
    out->set_status_code(static_cast<int>(ToGrpcCode(status.code())));
    out->set_error_message(status.message());
  }
  if (metrics == nullptr || status.code() == StatusCode::kCancelled) return;
  const double macropixels =
      static_cast<double>(session.settings.macro_rows()) *
      session.settings.macro_cols();
  metrics->queue_wait_seconds().Observe(queue_wait);
  metrics->total_seconds().Observe(total);
  if (status.ok()) {
    metrics->frames_ok().Increment();
    metrics->macropixels_ok().Increment(macropixels);
    metrics->decode_seconds().Observe(stages.decode_s);
    metrics->refine_seconds().Observe(stages.refine_s);
    metrics->estimate_seconds().Observe(stages.estimate_s);
  } else {
    metrics->frames_error().Increment();
    metrics->macropixels_error().Increment(macropixels);
  }
}

}  // namespace tof::server
