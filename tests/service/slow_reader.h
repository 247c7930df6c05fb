#pragma once
// A Reconstruct stream whose client writes frames and reads no result until
// told to, for the admission and shutdown tests. Its frames are 256 x 256
// subpixels, so each result (86 kB) is larger than the 64 kB receive
// window of a channel without BDP probing: once the client stops reading,
// the server's writes stall and the frames stay in flight on the server.

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include "service/server_fixture.h"

namespace tof::testing {

class SlowReader final {
 public:
  static constexpr int kRows = 256;
  static constexpr int kCols = 256;

  // Opens the stream on its own channel to 127.0.0.1:`port` and starts
  // writing the config (asking for `max_in_flight` frames, 0 = the
  // server's) and frames 0 .. frames-1 on a thread, until the server stops
  // taking them or the stream ends.
  SlowReader(int port, int frames, std::uint32_t max_in_flight = 0)
      : channel_(Connect(port, 64 << 20, /*bdp_probe=*/false)),
        stub_(v1::Reconstruction::NewStub(channel_)),
        stream_(stub_->Reconstruct(&context_)) {
    v1::StreamConfig config = MakeConfig(kRows, kCols);
    config.set_max_in_flight(max_in_flight);
    writer_ = std::thread([this, frames, config] {
      const v1::RawFrame frame = MakeFrame(0, kRows, kCols);
      if (!stream_->Write(ConfigRequest(config))) return;
      for (int i = 0; i < frames; ++i) {
        v1::RawFrame f = frame;
        f.set_frame_id(static_cast<std::uint64_t>(i));
        if (!stream_->Write(FrameRequest(std::move(f)))) return;
        written_.fetch_add(1);
      }
      stream_->WritesDone();
    });
  }
  ~SlowReader() {
    if (writer_.joinable()) {
      context_.TryCancel();
      writer_.join();
    }
  }
  SlowReader(const SlowReader&) = delete;
  SlowReader& operator=(const SlowReader&) = delete;

  // Frames the client's writes have handed to gRPC so far.
  int written() const { return written_.load(); }

  // Reads results until the stream ends, appending their frame ids and
  // status codes; returns the stream's status.
  grpc::Status ReadAll(std::vector<std::uint64_t>* frame_ids,
                       std::vector<int>* status_codes = nullptr) {
    v1::DepthResult r;
    while (stream_->Read(&r)) {
      frame_ids->push_back(r.frame_id());
      if (status_codes != nullptr) status_codes->push_back(r.status_code());
    }
    writer_.join();
    return stream_->Finish();
  }

  // Cancels the stream (as a client that gives up does); ReadAll then
  // returns CANCELLED.
  void Cancel() { context_.TryCancel(); }

 private:
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Reconstruction::Stub> stub_;
  grpc::ClientContext context_;
  std::unique_ptr<
      grpc::ClientReaderWriter<v1::ReconstructRequest, v1::DepthResult>>
      stream_;
  std::atomic<int> written_{0};
  std::thread writer_;
};

// Waits until the server's frames_read count stops growing (unchanged over
// 200 ms) and is positive; returns it, or -1 after `timeout`.
inline std::int64_t WaitUntilReadsStall(
    const server::TofServer& server,
    std::chrono::milliseconds timeout = std::chrono::seconds(15)) {
  std::int64_t last = -1;
  const bool stalled = WaitFor(
      [&] {
        const std::int64_t now = server.stats().frames_read.load();
        const bool stable = now == last && now > 0;
        last = now;
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        return stable;
      },
      timeout);
  return stalled ? server.stats().frames_read.load() : -1;
}

}  // namespace tof::testing
