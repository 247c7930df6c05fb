#pragma once
// The server's Prometheus metrics (prometheus-cpp), one registry per server.
// Families (names are a contract with deploy/ dashboards and alerts):
//   tof_frames_total{status="ok"|"error"}                     counter
//   tof_macropixels_total{status="ok"|"error"}                counter
//   tof_stage_duration_seconds{stage="decode"|"refine"|"estimate"|"total"}
//                                                             histogram
//   tof_queue_wait_seconds                                    histogram
//   tof_active_streams                                        gauge
//   tof_frames_in_flight                                      gauge
//   tof_in_flight_bytes (raw request bytes of those frames)   gauge
//   tof_rejected_streams_total (refused: --max-streams open)  counter
//   tof_admission_wait_seconds (a stream parked for
//     --max-in-flight-bytes until its read restarted)         histogram
//   tof_calibrations (stored calibration versions)            gauge
//   tof_calibration_store_up (1 while writes can be made)     gauge
//   tof_calibration_store_write_seconds (one put or delete)   histogram
//   tof_calibration_store_notify_lag_seconds (another
//     replica's write -> this replica's snapshot)             histogram
//   tof_build_info{kernels="avx512"|"avx2"|"generic", version="..."} = 1
//                                                             gauge
//   tof_rpc_errors_total{method, code}                        counter
// Histogram buckets: 1-2-5 steps from 10 us to 10 s.

#include <prometheus/counter.h>
#include <prometheus/exposer.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <memory>
#include <string>
#include <string_view>

#include "tof/status.h"

namespace tof::server {

class Metrics final {
 public:
  // `kernels`: the fast-kernel variant the process runs
  // (PolishBatchKernelIsa()), so a fleet's CPU mix shows on dashboards.
  Metrics(const std::string& version, const std::string& kernels);
  ~Metrics();
  Metrics(const Metrics&) = delete;
  Metrics& operator=(const Metrics&) = delete;

  // Serves /metrics on `listen` (host:port, port 0 = any). Errors when the
  // address cannot be bound.
  Status StartExposer(const std::string& listen);
  // The bound port, 0 when no exposer runs.
  int exposer_port() const;

  const std::shared_ptr<prometheus::Registry>& registry() const {
    return registry_;
  }

  static const prometheus::Histogram::BucketBoundaries& LatencyBuckets();

  prometheus::Counter& frames_ok() { return *frames_ok_; }
  prometheus::Counter& frames_error() { return *frames_error_; }
  prometheus::Counter& macropixels_ok() { return *macropixels_ok_; }
  prometheus::Counter& macropixels_error() { return *macropixels_error_; }
  prometheus::Histogram& decode_seconds() { return *decode_; }
  prometheus::Histogram& refine_seconds() { return *refine_; }
  prometheus::Histogram& estimate_seconds() { return *estimate_; }
  prometheus::Histogram& total_seconds() { return *total_; }
  prometheus::Histogram& queue_wait_seconds() { return *queue_wait_; }
  prometheus::Gauge& active_streams() { return *active_streams_; }
  prometheus::Gauge& frames_in_flight() { return *frames_in_flight_; }
  prometheus::Gauge& in_flight_bytes() { return *in_flight_bytes_; }
  prometheus::Counter& rejected_streams() { return *rejected_streams_; }
  prometheus::Histogram& admission_wait_seconds() { return *admission_wait_; }
  prometheus::Gauge& calibrations() { return *calibrations_; }
  prometheus::Gauge& calibration_store_up() { return *store_up_; }
  prometheus::Histogram& calibration_store_write_seconds() {
    return *store_write_;
  }
  prometheus::Histogram& calibration_store_notify_lag_seconds() {
    return *store_notify_lag_;
  }
  // Counts one failed RPC; `code` is the gRPC code name ("INVALID_ARGUMENT").
  void CountRpcError(std::string_view method, std::string_view code);

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  std::unique_ptr<prometheus::Exposer> exposer_;
  prometheus::Family<prometheus::Counter>* rpc_errors_ = nullptr;
  prometheus::Counter* frames_ok_ = nullptr;
  prometheus::Counter* frames_error_ = nullptr;
  prometheus::Counter* macropixels_ok_ = nullptr;
  prometheus::Counter* macropixels_error_ = nullptr;
  prometheus::Histogram* decode_ = nullptr;
  prometheus::Histogram* refine_ = nullptr;
  prometheus::Histogram* estimate_ = nullptr;
  prometheus::Histogram* total_ = nullptr;
  prometheus::Histogram* queue_wait_ = nullptr;
  prometheus::Gauge* active_streams_ = nullptr;
  prometheus::Gauge* frames_in_flight_ = nullptr;
  prometheus::Gauge* in_flight_bytes_ = nullptr;
  prometheus::Counter* rejected_streams_ = nullptr;
  prometheus::Histogram* admission_wait_ = nullptr;
  prometheus::Gauge* calibrations_ = nullptr;
  prometheus::Gauge* store_up_ = nullptr;
  prometheus::Histogram* store_write_ = nullptr;
  prometheus::Histogram* store_notify_lag_ = nullptr;
};

// gRPC status code name, e.g. "INVALID_ARGUMENT".
std::string_view GrpcCodeName(int code);

}  // namespace tof::server
