#include "tof/server/reconstruction_service.h"

#include <spdlog/spdlog.h>

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "tof/server/raw_messages.h"

namespace tof::server {
namespace {

constexpr std::string_view kStreamMethod = "Reconstruct";
constexpr std::string_view kUnaryMethod = "ReconstructFrame";
// The status message of a stream or unary call that was cancelled.
constexpr const char* kCancelledMessage =
    "cancelled by the client or its deadline";
// The status message (with UNAVAILABLE) of a stream ended or refused by
// Drain; clients take it as "re-send what was not answered elsewhere".
constexpr const char* kDrainingMessage =
    "tof-server draining: this replica is shutting down; every frame it read "
    "on this stream was answered, send the others to another replica";

void UpdatePeak(std::atomic<std::int64_t>* peak, std::int64_t value) {
  std::int64_t old = peak->load();
  while (value > old && !peak->compare_exchange_weak(old, value)) {
  }
}

}  // namespace

// One Reconstruct stream.
//
// Concurrency: reactions (OnReadDone, OnWriteDone, OnCancel) may run
// concurrently with each other and with threads finishing frames (pool
// threads, or an OnReadDone that runs a small frame after releasing mu_:
// gRPC calls OnDone only once every reaction has returned), with the
// budget's grant (OnBudgetGranted, on the thread that gave bytes back) and
// with Drain. All state lives under mu_, except the read's buffer, its
// parsed request and read_reserved_, which only the one read in flight and
// its OnReadDone touch. Every gRPC operation (StartRead, StartWrite,
// Finish) is issued by Pump(), which one thread at a time runs: it decides
// under the lock and acts outside it, and loops while others changed the
// state meanwhile. So no operation is ever started after Finish, and the
// lock is never held across a call into gRPC. Budget calls that give bytes
// back (and may so run other streams' grants) are made without mu_ held;
// lock order: the service's streams_mu_, then mu_, then the budget's.
//
// Lifetime: refs_ counts frames and configs being processed, running
// pumps, a request parked in the budget and Drain; the object deletes
// itself once gRPC called OnDone and refs_ is 0.
class ReconstructStream final
    : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  ReconstructStream(ReconstructionService* service,
                    grpc::CallbackServerContext* context)
      : service_(service),
        context_(context),
        peer_(context->peer()),
        account_(service->budget_, [this] { OnBudgetGranted(); }) {
    service_->stats_.live_streams.fetch_add(1);
    service_->metrics_->active_streams().Increment();
  }

  // Starts the first read (of the configuration).
  void Start() { Pump(); }

  // A reference for ReconstructionService::Drain, unless the stream is
  // being deleted already.
  bool TryRef() {
    std::lock_guard<std::mutex> lock(mu_);
    if (done_ && refs_ == 0) return false;
    ++refs_;
    return true;
  }

  // Stops reading; the stream ends once every frame it read is answered.
  // Drops the reference TryRef took.
  void Drain() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      draining_ = true;
    }
    Pump();
    Release();
  }

  void OnReadDone(bool ok) override {
    std::optional<FrameTask> here;  // a frame to reconstruct on this thread
    // Outside the lock: no read is in flight, so nothing else touches
    // read_bytes_, reading_ or read_reserved_ until this reaction starts
    // the next one.
    const std::uint64_t request_bytes = ok ? read_bytes_.Length() : 0;
    const std::string error =
        ok ? ParseRequest(&read_bytes_, "ReconstructRequest", &reading_) : "";
    InFlightBudget::Charge charge;
    if (read_reserved_) {
      if (ok) {
        charge = account_.Commit(request_bytes);
      } else {
        account_.CancelReservation();
      }
      read_reserved_ = false;
    }
    bool taken = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      read_in_flight_ = false;
      if (!ok) {
        reads_done_ = true;  // half-close by the client, or cancellation
        if (context_->IsCancelled()) EndCancelledLocked();
      } else if (finished_ || end_status_) {
        // Ending (or drained and finished): the request is not taken.
      } else if (!configured_ && !error.empty()) {
        EndLocked(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                               error + " (the stream's first request)"));
      } else if (!configured_) {
        HandleConfigLocked();
      } else {
        here = HandleFrameLocked(error, charge, &taken);
      }
    }
    if (!taken && charge.bytes > 0) account_.Release(charge);
    // The next read starts first, so the stream's next frame can arrive
    // (and be reconstructed on another thread) while this one runs.
    Pump();
    // Last: RunFrame's Release may delete this reactor.
    if (here) RunFrame(std::move(*here));
  }

  void OnWriteDone(bool ok) override {
    InFlightBudget::Charge answered;
    {
      std::lock_guard<std::mutex> lock(mu_);
      write_in_flight_ = false;
      write_bytes_.Clear();
      if (!ok) {
        broken_ = true;
        EndLocked(grpc::Status(grpc::StatusCode::CANCELLED,
                               "the client stopped receiving results"));
      } else {
        --in_flight_;
        service_->metrics_->frames_in_flight().Decrement();
        answered = writing_charge_;
      }
      writing_charge_ = {};
    }
    // The frame is answered: its bytes go back to the budget (on !ok they
    // stay held until the stream is deleted).
    if (ok) account_.Release(answered);
    Pump();
  }

  void OnCancel() override {
    {
      std::lock_guard<std::mutex> lock(mu_);
      cancellation_.Cancel();
      EndCancelledLocked();
    }
    Pump();
  }

  void OnDone() override {
    bool destroy = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      done_ = true;
      destroy = refs_ == 0;
    }
    if (destroy) delete this;
  }

 private:
  ~ReconstructStream() override {
    {
      std::lock_guard<std::mutex> lock(service_->streams_mu_);
      service_->streams_.erase(this);
    }
    service_->metrics_->frames_in_flight().Decrement(
        static_cast<double>(in_flight_));
    service_->metrics_->active_streams().Decrement();
    service_->stats_.live_streams.fetch_sub(1);
    // account_ (destroyed after this body) gives back what the stream
    // still holds in the budget.
  }

  // The budget granted the request parked by ReserveLocked.
  void OnBudgetGranted() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      parked_ = false;
      granted_ = true;
    }
    Pump();
    Release();  // the reference the parked request held
  }

  // The stream ends with `status` once no operation is pending.
  void EndLocked(grpc::Status status) {
    if (!end_status_) end_status_ = std::move(status);
  }
  void EndCancelledLocked() {
    EndLocked(grpc::Status(grpc::StatusCode::CANCELLED, kCancelledMessage));
  }

  // Validating the config and building the pipeline (an IDFT grid can take
  // tens of milliseconds) runs on the pool, not in the reaction; no read is
  // started until it is done.
  void HandleConfigLocked() {
    if (!reading_.has_config()) {
      EndLocked(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                             "config: the first request of a Reconstruct "
                             "stream must carry the stream configuration"));
      return;
    }
    auto config = std::make_shared<v1::StreamConfig>();
    config->Swap(reading_.mutable_config());
    reading_.Clear();
    configuring_ = true;
    ++refs_;
    service_->pool_->Submit([this, config] {
      Session session;
      grpc::Status opened =
          OpenSession(*config, *service_->store_, service_->limits_, &session);
      {
        std::lock_guard<std::mutex> lock(mu_);
        configuring_ = false;
        if (!opened.ok()) {
          EndLocked(std::move(opened));
        } else {
          session_ = std::make_shared<const Session>(std::move(session));
          configured_ = true;
          LogSessionLocked();
        }
      }
      Pump();
      Release();
    });
  }

  void LogSessionLocked() const {
    const auto& s = session_->settings;
    spdlog::debug(
        "stream {}: {}x{} subpixels, {}, max_paths {}, calibration "
        "\"{}\" v{}, max_in_flight {}",
        peer_,
        s.geometry.rows,
        s.geometry.cols,
        MethodName(s.pipeline.method),
        s.pipeline.max_paths,
        session_->calibration ? session_->calibration->id : "",
        session_->calibration ? session_->calibration->version : 0,
        session_->max_in_flight);
  }

  // A frame accepted by the stream, to be reconstructed.
  struct FrameTask {
    std::uint64_t seq;
    std::shared_ptr<v1::RawFrame> frame;
    std::shared_ptr<const Session> session;
    Clock::time_point received;
    std::string request_error;  // why the request is not a frame, or empty
    bool split;                 // over the pool (large frames) or in one piece
    InFlightBudget::Charge charge;  // its request bytes in the budget
  };

  // A result ready to be written, with the bytes its frame holds.
  struct Answer {
    v1::DepthResult result;
    InFlightBudget::Charge charge;
  };

  // Accepts the frame just read (or, with `request_error`, a request that did
  // not parse: it gets an error result in its place in the stream), setting
  // *taken. Returns it when it is to be reconstructed on the calling (gRPC)
  // thread; otherwise it has gone to the pool (or was refused: *taken false).
  std::optional<FrameTask> HandleFrameLocked(std::string request_error,
                                             InFlightBudget::Charge charge,
                                             bool* taken) {
    if (reading_.has_config()) {
      EndLocked(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                             "config: sent again after the first request; a "
                             "stream has one configuration"));
      return std::nullopt;
    }
    *taken = true;
    ++in_flight_;
    ++refs_;
    service_->metrics_->frames_in_flight().Increment();
    service_->stats_.frames_read.fetch_add(1);
    UpdatePeak(&service_->stats_.peak_stream_in_flight, in_flight_);
    FrameTask task;
    task.seq = next_seq_++;
    task.charge = charge;
    // Moving the frame out is cheap (the sample bytes are not copied).
    task.frame = std::make_shared<v1::RawFrame>();
    if (reading_.has_frame()) task.frame->Swap(reading_.mutable_frame());
    task.request_error = std::move(request_error);
    if (task.request_error.empty() &&
        reading_.kind_case() == v1::ReconstructRequest::KIND_NOT_SET) {
      task.request_error = "request: carries neither config nor frame";
    }
    reading_.Clear();
    task.received = Clock::now();
    task.session = session_;
    const auto& geometry = session_->settings.geometry;
    const std::size_t subpixels = static_cast<std::size_t>(geometry.rows) *
                                  static_cast<std::size_t>(geometry.cols);
    task.split = subpixels > service_->inline_max_subpixels_;
    if (!task.split) {
      service_->stats_.frames_inline.fetch_add(1);
      return task;
    }
    service_->pool_->Submit([this, task = std::move(task)]() mutable {
      RunFrame(std::move(task));
    });
    return std::nullopt;
  }

  // On a pool thread, or on the gRPC thread that read the frame.
  void RunFrame(FrameTask task) {
    v1::DepthResult result;
    if (!cancellation_.cancelled()) {
      if (!task.request_error.empty()) {
        result.set_status_code(
            static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
        result.set_error_message(task.request_error);
        service_->metrics_->frames_error().Increment();
      } else {
        ProcessFrame(*task.session,
                     *task.frame,
                     task.split ? service_->pool_ : nullptr,
                     service_->metrics_,
                     task.received,
                     Clock::now(),
                     &cancellation_,
                     &result);
      }
    }
    // The request's bytes are freed here; only the result waits.
    task.frame.reset();
    account_.Reconstructed(task.charge);
    {
      std::lock_guard<std::mutex> lock(mu_);
      ready_.emplace(task.seq, Answer{std::move(result), task.charge});
    }
    Pump();
    Release();
  }

  void Release() {
    bool destroy = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      destroy = --refs_ == 0 && done_;
    }
    if (destroy) delete this;
  }

  struct Actions {
    bool read = false;
    // The next result to write: serialised into write_bytes_ and dropped,
    // so a result waiting for a slow client is held once, as bytes.
    std::optional<v1::DepthResult> write;
    std::optional<grpc::Status> finish;
    bool cancel_reservation = false;  // a granted request no longer wanted
  };

  // Asks the budget for the next frame read's room; false when parked.
  bool ReserveLocked() {
    if (account_.Reserve(session_->frame_request_bytes)) return true;
    parked_ = true;
    ++refs_;  // until OnBudgetGranted, or a successful Withdraw
    return false;
  }

  // The stream will not read again: takes back a parked or granted request.
  void WithdrawLocked(Actions* a) {
    if (parked_ && account_.Withdraw()) {
      parked_ = false;
      --refs_;  // never the last: the running Pump holds one
    }
    if (granted_) {
      granted_ = false;
      a->cancel_reservation = true;
    }
  }

  Actions DecideLocked() {
    Actions a;
    if (finished_) {
      WithdrawLocked(&a);  // a grant that raced the end
      return a;
    }
    if (end_status_) {
      WithdrawLocked(&a);
      if (!read_in_flight_ && !write_in_flight_) {
        finished_ = true;
        a.finish = *end_status_;
      }
      return a;
    }
    if (!write_in_flight_) {
      auto it = ready_.find(next_write_);
      if (it != ready_.end()) {
        a.write = std::move(it->second.result);
        writing_charge_ = it->second.charge;
        ready_.erase(it);
        ++next_write_;
        write_in_flight_ = true;
      }
    }
    const unsigned limit = configured_ ? session_->max_in_flight : 1;
    const bool want_read = !read_in_flight_ && !reads_done_ && !configuring_ &&
                           !draining_ && in_flight_ < limit;
    if (!want_read) {
      WithdrawLocked(&a);
    } else if (!configured_) {
      read_in_flight_ = true;  // the configuration: not counted in the budget
      a.read = true;
    } else if (granted_ || (!parked_ && ReserveLocked())) {
      granted_ = false;
      read_reserved_ = true;
      read_in_flight_ = true;
      a.read = true;
    }
    if (reads_done_ && in_flight_ == 0 && !read_in_flight_ &&
        !write_in_flight_) {
      finished_ = true;
      a.finish = grpc::Status::OK;
    } else if (draining_ && in_flight_ == 0) {
      // Every frame read is answered (so no write is in flight); a read
      // still waiting for the client ends with the stream.
      finished_ = true;
      a.finish = grpc::Status(grpc::StatusCode::UNAVAILABLE, kDrainingMessage);
    }
    return a;
  }

  void Pump() {
    std::unique_lock<std::mutex> lock(mu_);
    if (pumping_) {
      repump_ = true;
      return;
    }
    pumping_ = true;
    ++refs_;
    do {
      repump_ = false;
      Actions a = DecideLocked();
      lock.unlock();
      if (a.cancel_reservation) account_.CancelReservation();
      if (a.write) {
        const grpc::Status serialized =
            SerializeResponse(*a.write, &write_bytes_);
        a.write.reset();
        if (serialized.ok()) {
          StartWrite(&write_bytes_);
        } else {
          lock.lock();
          write_in_flight_ = false;
          EndLocked(grpc::Status(grpc::StatusCode::INTERNAL,
                                 "result: " + serialized.error_message()));
          repump_ = true;
          lock.unlock();
        }
      }
      if (a.read) StartRead(&read_bytes_);
      if (a.finish) {
        if (!a.finish->ok()) {
          service_->metrics_->CountRpcError(
              kStreamMethod, GrpcCodeName(a.finish->error_code()));
          const bool routine =
              a.finish->error_code() == grpc::StatusCode::CANCELLED ||
              a.finish->error_message() == kDrainingMessage;
          spdlog::log(routine ? spdlog::level::debug : spdlog::level::info,
                      "stream {} ended: {}",
                      peer_,
                      a.finish->error_message());
        }
        Finish(*a.finish);
      }
      lock.lock();
    } while (repump_);
    pumping_ = false;
    const bool destroy = --refs_ == 0 && done_;
    lock.unlock();
    if (destroy) delete this;
  }

  ReconstructionService* const service_;
  // Valid only until gRPC calls OnDone, which may come while a pool task
  // of this stream still runs: such tasks must not touch it.
  grpc::CallbackServerContext* const context_;
  // The client's address, read once while the call is alive (for logs).
  const std::string peer_;
  // Set by OnCancel; the frames running poll it (Pipeline::Run).
  Cancellation cancellation_;
  // The stream's bytes in the server-wide budget.
  InFlightBudget::Account account_;

  std::mutex mu_;
  grpc::ByteBuffer read_bytes_;     // target of the one read in flight
  v1::ReconstructRequest reading_;  // read_bytes_, parsed
  bool read_reserved_ = false;      // the read in flight holds a reservation
  grpc::ByteBuffer write_bytes_;    // the result of the one write in flight
  InFlightBudget::Charge writing_charge_;  // the bytes of its frame
  std::shared_ptr<const Session> session_;
  std::map<std::uint64_t, Answer> ready_;  // done, not yet written
  std::uint64_t next_seq_ = 0;             // frames accepted
  std::uint64_t next_write_ = 0;           // next frame to write
  unsigned in_flight_ = 0;                 // accepted, not yet written
  int refs_ = 0;
  bool configured_ = false;
  bool configuring_ = false;  // OpenSession running on the pool
  bool parked_ = false;       // a request waits in the budget
  bool granted_ = false;      // the budget granted it; the read not started
  bool draining_ = false;
  bool read_in_flight_ = false;
  bool write_in_flight_ = false;
  bool reads_done_ = false;
  bool broken_ = false;
  bool finished_ = false;
  bool done_ = false;
  bool pumping_ = false;
  bool repump_ = false;
  std::optional<grpc::Status> end_status_;
};

// A stream refused before it starts (--max-streams, draining).
class RefusedStream final
    : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  explicit RefusedStream(grpc::Status status) { Finish(std::move(status)); }
  void OnDone() override { delete this; }
};

ReconstructionService::ReconstructionService(const CalibrationStore* store,
                                             WorkerPool* pool,
                                             Metrics* metrics,
                                             InFlightBudget* budget,
                                             SessionLimits limits,
                                             std::size_t inline_max_subpixels,
                                             unsigned max_streams)
    : store_(store),
      pool_(pool),
      metrics_(metrics),
      budget_(budget),
      limits_(limits),
      inline_max_subpixels_(inline_max_subpixels),
      max_streams_(max_streams) {}

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>*
ReconstructionService::Reconstruct(grpc::CallbackServerContext* context) {
  ReconstructStream* stream = nullptr;
  grpc::Status refused;
  {
    std::lock_guard<std::mutex> lock(streams_mu_);
    if (draining_) {
      refused = grpc::Status(grpc::StatusCode::UNAVAILABLE, kDrainingMessage);
    } else if (streams_.size() >= max_streams_) {
      refused = grpc::Status(
          grpc::StatusCode::RESOURCE_EXHAUSTED,
          "--max-streams " + std::to_string(max_streams_) +
              ": that many "
              "Reconstruct streams are open on this server; retry later or on "
              "another replica");
    } else {
      stream = new ReconstructStream(this, context);
      streams_.insert(stream);
    }
  }
  if (stream != nullptr) {
    stream->Start();
    return stream;
  }
  if (refused.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
    metrics_->rejected_streams().Increment();
  }
  metrics_->CountRpcError(kStreamMethod, GrpcCodeName(refused.error_code()));
  spdlog::debug(
      "stream {} refused: {}", context->peer(), refused.error_message());
  return new RefusedStream(std::move(refused));
}

void ReconstructionService::Drain() {
  std::vector<ReconstructStream*> streams;
  {
    std::lock_guard<std::mutex> lock(streams_mu_);
    draining_ = true;
    for (ReconstructStream* stream : streams_) {
      if (stream->TryRef()) streams.push_back(stream);
    }
  }
  for (ReconstructStream* stream : streams) stream->Drain();
}

grpc::ServerUnaryReactor* ReconstructionService::ReconstructFrame(
    grpc::CallbackServerContext* context,
    const grpc::ByteBuffer* request_bytes,
    grpc::ByteBuffer* response_bytes) {
  const Clock::time_point received = Clock::now();
  grpc::ServerUnaryReactor* reactor = nullptr;
  auto* call =
      RawUnaryCall<v1::ReconstructFrameRequest, v1::DepthResult>::Start(
          request_bytes, response_bytes, kUnaryMethod, metrics_, &reactor);
  if (call == nullptr) return reactor;
  // Everything, including building the pipeline, runs on the pool.
  pool_->Submit([this, call, received, context] {
    if (context->IsCancelled()) {
      call->Finish(grpc::Status(grpc::StatusCode::CANCELLED, "cancelled"));
      return;
    }
    const v1::ReconstructFrameRequest& request = call->request();
    if (!request.has_config()) {
      call->Finish(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                                "config: absent; a ReconstructFrame request "
                                "carries its configuration and one frame"));
      return;
    }
    Session session;
    grpc::Status opened =
        OpenSession(request.config(), *store_, limits_, &session);
    if (!opened.ok()) {
      call->Finish(opened);
      return;
    }
    ProcessFrame(session,
                 request.frame(),
                 pool_,
                 metrics_,
                 received,
                 Clock::now(),
                 call->cancellation(),
                 call->response());
    if (call->response()->status_code() ==
        static_cast<int>(grpc::StatusCode::CANCELLED)) {
      call->Finish(
          grpc::Status(grpc::StatusCode::CANCELLED, kCancelledMessage));
      return;
    }
    call->Finish(grpc::Status::OK);
  });
  return reactor;
}

}  // namespace tof::server
