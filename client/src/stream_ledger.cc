#include "stream_ledger.h"

#include <string>
#include <utility>

namespace tof::client::internal {

void StreamLedger::Sent(std::uint64_t index,
                        std::uint64_t frame_id,
                        Clock::time_point now) {
  if (report_.sent == 0) first_send_ = now;
  in_flight_.push_back({index, frame_id, now});
  ++report_.sent;
}

StreamLedger::Answer StreamLedger::Received(const tof::v1::DepthResult& result,
                                            Clock::time_point now) {
  last_result_ = now;
  ++report_.received;
  if (result.status_code() == 0) {
    ++report_.ok;
  } else {
    ++report_.errors_by_status[RpcCodeName(result.status_code())];
  }
  if (in_flight_.empty()) {
    ++report_.out_of_order;
    return {report_.received - 1, 0.0};
  }
  const InFlight entry = in_flight_.front();
  in_flight_.pop_front();
  if (result.frame_id() != entry.frame_id) ++report_.out_of_order;
  return {entry.index,
          std::chrono::duration<double>(now - entry.sent_at).count()};
}

StreamRunReport StreamLedger::Finish(const grpc::Status& status) {
  report_.final_status = status;
  if (!status.ok()) {
    ++report_.errors_by_status["stream:" + RpcCodeName(status.error_code())];
  }
  if (report_.received > 0) {
    report_.elapsed_s =
        std::chrono::duration<double>(last_result_ - first_send_).count();
  }
  return std::move(report_);
}

}  // namespace tof::client::internal
