#pragma once
// The load: N Reconstruct streams, each on its own connection, whose
// client sends frames as fast as the server takes them and never reads a
// result. One request is built and serialised once and every write of
// every stream shares its bytes, so the client itself holds one frame.
// Callback API, no client threads of its own.

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "service/server_fixture.h"

namespace tof::testing {

class SlowStreamLoad final {
 public:
  // Opens `streams` streams to `target` with rows x cols four-tap float32
  // frames (1024 x 1024: 16 MiB each) and starts writing.
  SlowStreamLoad(const std::string& target, int streams, int rows, int cols) {
    config_ = MessageBytes(ConfigRequest(MakeConfig(rows, cols)));
    frame_ = MessageBytes(FrameRequest(MakeFrame(0, rows, cols)));
    for (int i = 0; i < streams; ++i) {
      grpc::ChannelArguments args;
      args.SetMaxSendMessageSize(64 << 20);
      args.SetMaxReceiveMessageSize(64 << 20);
      args.SetInt("tof.testing.connection", i);  // one connection each
      auto channel = grpc::CreateCustomChannel(
          target, grpc::InsecureChannelCredentials(), args);
      streams_.push_back(std::make_unique<Stream>(this, std::move(channel)));
    }
    for (auto& stream : streams_) stream->Begin();
  }
  // Cancels every stream and waits until gRPC is done with each.
  ~SlowStreamLoad() {
    cancelling_.store(true);
    for (auto& stream : streams_) stream->context.TryCancel();
    std::unique_lock<std::mutex> lock(mu_);
    done_cv_.wait(
        lock, [this] { return ended_ == static_cast<int>(streams_.size()); });
  }
  SlowStreamLoad(const SlowStreamLoad&) = delete;
  SlowStreamLoad& operator=(const SlowStreamLoad&) = delete;

  // Frames whose write completed (the server's transport took them).
  std::int64_t frames_written() const { return frames_written_.load(); }

  // Waits until frames_written() has not changed for `quiet` (the server
  // stopped taking frames), at most `timeout`; false on timeout.
  bool WaitUntilStalled(std::chrono::milliseconds quiet,
                        std::chrono::milliseconds timeout) const {
    const auto end = std::chrono::steady_clock::now() + timeout;
    std::int64_t last = frames_written();
    auto since = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      const std::int64_t now = frames_written();
      if (now != last) {
        last = now;
        since = std::chrono::steady_clock::now();
      } else if (now > 0 && std::chrono::steady_clock::now() - since >= quiet) {
        return true;
      }
    }
    return false;
  }
  // Streams that ended before the destructor cancelled them, and the
  // codes they ended with.
  std::vector<grpc::StatusCode> ended_early() const {
    std::lock_guard<std::mutex> lock(mu_);
    return ended_early_;
  }
  std::size_t frame_bytes() const { return frame_.Length(); }

 private:
  struct Stream final
      : grpc::ClientBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
    Stream(SlowStreamLoad* load, std::shared_ptr<grpc::Channel> channel)
        : load(load), stub(std::move(channel)) {}
    void Begin() {
      stub.PrepareBidiStreamingCall(&context,
                                    "/tof.v1.Reconstruction/Reconstruct",
                                    grpc::StubOptions(),
                                    this);
      StartWrite(&load->config_);
      StartCall();
    }
    void OnWriteDone(bool ok) override {
      if (!ok) return;  // the stream ended; OnDone follows
      if (wrote_config) load->frames_written_.fetch_add(1);
      wrote_config = true;
      StartWrite(&load->frame_);
    }
    void OnDone(const grpc::Status& status) override { load->Ended(status); }

    SlowStreamLoad* const load;
    grpc::GenericStub stub;
    grpc::ClientContext context;
    bool wrote_config = false;
  };

  void Ended(const grpc::Status& status) {
    std::lock_guard<std::mutex> lock(mu_);
    if (!cancelling_.load()) ended_early_.push_back(status.error_code());
    ++ended_;
    done_cv_.notify_all();
  }

  grpc::ByteBuffer config_;
  grpc::ByteBuffer frame_;
  std::vector<std::unique_ptr<Stream>> streams_;
  std::atomic<std::int64_t> frames_written_{0};
  std::atomic<bool> cancelling_{false};
  mutable std::mutex mu_;
  std::condition_variable done_cv_;
  int ended_ = 0;
  std::vector<grpc::StatusCode> ended_early_;
};

}  // namespace tof::testing
