#include "tof/server/metrics.h"

#include <exception>

#include "tof/wire/enums.h"

namespace tof::server {

Metrics::Metrics(const std::string& version, const std::string& kernels)
    : registry_(std::make_shared<prometheus::Registry>()) {
  using prometheus::BuildCounter;
  using prometheus::BuildGauge;
  using prometheus::BuildHistogram;
  prometheus::Registry& r = *registry_;

  auto& frames = BuildCounter()
                     .Name("tof_frames_total")
                     .Help("Frames reconstructed, by outcome")
                     .Register(r);
  frames_ok_ = &frames.Add({{"status", "ok"}});
  frames_error_ = &frames.Add({{"status", "error"}});

  auto& macropixels = BuildCounter()
                          .Name("tof_macropixels_total")
                          .Help(
                              "Macro-pixels of the frames reconstructed, by "
                              "frame outcome")
                          .Register(r);
  macropixels_ok_ = &macropixels.Add({{"status", "ok"}});
  macropixels_error_ = &macropixels.Add({{"status", "error"}});

  auto& stages = BuildHistogram()
                     .Name("tof_stage_duration_seconds")
                     .Help("Server wall time per pipeline stage per frame")
                     .Register(r);
  decode_ = &stages.Add({{"stage", "decode"}}, LatencyBuckets());
  refine_ = &stages.Add({{"stage", "refine"}}, LatencyBuckets());
  estimate_ = &stages.Add({{"stage", "estimate"}}, LatencyBuckets());
  total_ = &stages.Add({{"stage", "total"}}, LatencyBuckets());

  queue_wait_ = &BuildHistogram()
                     .Name("tof_queue_wait_seconds")
                     .Help("Time a frame waited for a worker thread")
                     .Register(r)
                     .Add({}, LatencyBuckets());
  active_streams_ = &BuildGauge()
                         .Name("tof_active_streams")
                         .Help("Reconstruct streams open now")
                         .Register(r)
                         .Add({});
  frames_in_flight_ = &BuildGauge()
                           .Name("tof_frames_in_flight")
                           .Help(
                               "Frames read but not yet answered, all "
                               "streams")
                           .Register(r)
                           .Add({});
  in_flight_bytes_ = &BuildGauge()
                          .Name("tof_in_flight_bytes")
                          .Help(
                              "Raw request bytes of the frames read but not "
                              "yet answered, all streams "
                              "(--max-in-flight-bytes)")
                          .Register(r)
                          .Add({});
  rejected_streams_ = &BuildCounter()
                           .Name("tof_rejected_streams_total")
                           .Help(
                               "Reconstruct streams refused with "
                               "RESOURCE_EXHAUSTED because --max-streams "
                               "were open")
                           .Register(r)
                           .Add({});
  admission_wait_ = &BuildHistogram()
                         .Name("tof_admission_wait_seconds")
                         .Help(
                             "Time a stream waited for room in "
                             "--max-in-flight-bytes before its next read "
                             "started")
                         .Register(r)
                         .Add({}, LatencyBuckets());
  calibrations_ = &BuildGauge()
                       .Name("tof_calibrations")
                       .Help("Calibration versions in the store")
                       .Register(r)
                       .Add({});
  store_up_ = &BuildGauge()
                   .Name("tof_calibration_store_up")
                   .Help("1 while the calibration store can take writes")
                   .Register(r)
                   .Add({});
  store_write_ = &BuildHistogram()
                      .Name("tof_calibration_store_write_seconds")
                      .Help(
                          "Time of one calibration put or delete in the "
                          "store, durable")
                      .Register(r)
                      .Add({}, LatencyBuckets());
  store_notify_lag_ = &BuildHistogram()
                           .Name("tof_calibration_store_notify_lag_seconds")
                           .Help(
                               "From another replica's calibration write to "
                               "this replica's snapshot (clocks of both)")
                           .Register(r)
                           .Add({}, LatencyBuckets());
  BuildGauge()
      .Name("tof_build_info")
      .Help("Build information; the value is always 1")
      .Register(r)
      .Add({{"version", version}, {"kernels", kernels}})
      .Set(1);
  rpc_errors_ = &BuildCounter()
                     .Name("tof_rpc_errors_total")
                     .Help("RPCs that ended with a non-OK status")
                     .Register(r);
}

Metrics::~Metrics() = default;

Status Metrics::StartExposer(const std::string& listen) {
  try {
    auto exposer = std::make_unique<prometheus::Exposer>(listen);
    exposer->RegisterCollectable(registry_);
    exposer_ = std::move(exposer);
  } catch (const std::exception& e) {
    return InvalidArgument("--metrics-listen " + listen +
                           ": cannot serve metrics: " + e.what());
  }
  return Status::Ok();
}

int Metrics::exposer_port() const {
  if (!exposer_) return 0;
  const std::vector<int> ports = exposer_->GetListeningPorts();
  return ports.empty() ? 0 : ports.front();
}

const prometheus::Histogram::BucketBoundaries& Metrics::LatencyBuckets() {
  static const prometheus::Histogram::BucketBoundaries kBuckets = [] {
    prometheus::Histogram::BucketBoundaries b;
    for (double decade = 1e-5; decade < 10.0; decade *= 10.0) {
      b.push_back(decade);
      b.push_back(2 * decade);
      b.push_back(5 * decade);
    }
    b.push_back(10.0);
    return b;
  }();
  return kBuckets;
}

void Metrics::CountRpcError(std::string_view method, std::string_view code) {
  rpc_errors_
      ->Add({{"method", std::string(method)}, {"code", std::string(code)}})
      .Increment();
}

std::string_view GrpcCodeName(int code) {
  return wire::GrpcCodeName(code).value_or("UNKNOWN");
}

}  // namespace tof::server
