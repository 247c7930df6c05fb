#include "stream_ledger.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace tof::client {

bool IsFailoverStatus(const grpc::Status& status) {
  switch (status.error_code()) {
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::CANCELLED:
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
    case grpc::StatusCode::ABORTED:
      return true;
    default:
      return false;
  }
}

double FailoverBackoffSeconds(const FailoverOptions& options,
                              std::uint32_t attempt,
                              double unit_jitter) {
  const double exponent =
      static_cast<double>(std::min<std::uint32_t>(attempt, 32) - 1);
  const double base = std::min(options.max_backoff_s,
                               options.initial_backoff_s * std::exp2(exponent));
  return base * (0.5 + 0.5 * std::clamp(unit_jitter, 0.0, 1.0));
}

}  // namespace tof::client

namespace tof::client::internal {

void StreamLedger::Sent(std::uint64_t index,
                        std::uint64_t frame_id,
                        Clock::time_point now,
                        Request request) {
  if (report_.sent == 0) first_send_ = now;
  in_flight_.push_back({index, frame_id, now, std::move(request)});
  ++report_.sent;
}

StreamLedger::Answer StreamLedger::Received(const tof::v1::DepthResult& result,
                                            Clock::time_point now) {
  const auto match = std::find_if(
      in_flight_.begin(), in_flight_.end(), [&](const InFlight& f) {
        return f.frame_id == result.frame_id();
      });
  if (match == in_flight_.end()) {
    ++report_.duplicates;
    return {false, 0, 0.0};
  }
  if (match != in_flight_.begin()) ++report_.out_of_order;
  last_result_ = now;
  ++report_.received;
  ++since_reconnect_;
  if (result.status_code() == 0) {
    ++report_.ok;
  } else {
    ++report_.errors_by_status[RpcCodeName(result.status_code())];
  }
  if (result.status_code() == 0) {
    if (!saw_result_) {
      saw_result_ = true;
      calibration_version_ = result.calibration_version();
    } else if (result.calibration_version() != calibration_version_) {
      ++report_.calibration_mismatches;
    }
  }
  const InFlight entry = in_flight_.front();
  in_flight_.pop_front();
  return {true,
          entry.index,
          std::chrono::duration<double>(now - entry.sent_at).count()};
}

std::vector<StreamLedger::Request> StreamLedger::Reconnect() {
  std::vector<Request> out;
  out.reserve(in_flight_.size());
  for (const InFlight& f : in_flight_) out.push_back(f.request);
  ++report_.reconnects;
  report_.frames_resent += out.size();
  since_reconnect_ = 0;
  server_noted_ = false;
  return out;
}

StreamRunReport StreamLedger::Finish(const grpc::Status& status) {
  report_.final_status = status;
  report_.frames_lost = in_flight_.size();
  if (!status.ok()) {
    ++report_.errors_by_status["stream:" + RpcCodeName(status.error_code())];
  }
  if (report_.received > 0) {
    report_.elapsed_s =
        std::chrono::duration<double>(last_result_ - first_send_).count();
  }
  return std::move(report_);
}

tof::v1::StreamConfig FailoverConfig(const tof::v1::StreamConfig& config,
                                     const StreamLedger& ledger) {
  tof::v1::StreamConfig out = config;
  if (out.calibration_version() == 0 && ledger.calibration_version() != 0) {
    out.set_calibration_version(ledger.calibration_version());
  }
  return out;
}

}  // namespace tof::client::internal
