#pragma once
// A fake Reconstruction service on a loopback port, for the tests of the
// stream runners (stream_runner.h, async_stream_runner.h), and a fixture
// that starts it in-process with a stub for it.

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tof/client/stream_runner.h"
#include "tof/v1/reconstruction.grpc.pb.h"

namespace tof::client {

// Echoes one result per frame, `delay` after reading it. Frames whose id is
// divisible by `fail_every` get a per-frame INVALID_ARGUMENT; a frame with
// id `abort_at` ends the stream with RESOURCE_EXHAUSTED. A config with
// calibration_id kUnknownCalibration is refused with INVALID_ARGUMENT.
// `hold_results`: every result is written only after the client's
// half-close. `hang`: no result at all; the call waits for its cancellation
// (the client's deadline). `drop_streams` streams in a row (the first ones)
// each read `drop_after_reads` frames, answer all but the last
// `drop_unanswered` of them and end with UNAVAILABLE, as a replica that goes
// away does. Counts streams, and the most open at once; records every
// config and every frame id read, in order, and when the last frame and the
// half-close arrived.
class FakeReconstruction final : public tof::v1::Reconstruction::Service {
 public:
  static constexpr const char* kUnknownCalibration = "missing";

  std::uint64_t fail_every = 0;
  std::uint64_t abort_at = ~std::uint64_t{0};
  std::chrono::milliseconds delay{0};
  bool hold_results = false;
  bool hang = false;
  std::atomic<int> drop_streams{0};
  std::uint64_t drop_after_reads = 0;
  std::uint64_t drop_unanswered = 0;
  std::atomic<int> streams{0};
  std::atomic<int> max_open{0};
  std::atomic<bool> saw_config_first{true};

  grpc::Status Reconstruct(
      grpc::ServerContext* context,
      grpc::ServerReaderWriter<tof::v1::DepthResult,
                               tof::v1::ReconstructRequest>* stream) override {
    ++streams;
    const int now_open = ++open_;
    int most = max_open.load();
    while (now_open > most && !max_open.compare_exchange_weak(most, now_open)) {
    }
    grpc::Status status = Serve(context, stream);
    --open_;
    return status;
  }

 private:
  grpc::Status Serve(
      grpc::ServerContext* context,
      grpc::ServerReaderWriter<tof::v1::DepthResult,
                               tof::v1::ReconstructRequest>* stream) {
    tof::v1::ReconstructRequest request;
    if (!stream->Read(&request) || !request.has_config()) {
      saw_config_first = false;
      return {grpc::StatusCode::INVALID_ARGUMENT, "config first"};
    }
    if (request.config().calibration_id() == kUnknownCalibration) {
      return {grpc::StatusCode::INVALID_ARGUMENT, "unknown calibration"};
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      configs_.push_back(request.config());
    }
    const bool drop = drop_streams.fetch_sub(1) > 0;
    std::uint64_t reads = 0;
    std::vector<tof::v1::DepthResult> held;
    while (stream->Read(&request)) {
      if (!request.has_frame()) {
        return {grpc::StatusCode::INVALID_ARGUMENT, "second config"};
      }
      const auto id = request.frame().frame_id();
      {
        std::lock_guard<std::mutex> lock(mu_);
        frames_read_.push_back(id);
        last_frame_read_at_ = std::chrono::steady_clock::now();
      }
      ++reads;
      if (drop && reads > drop_after_reads - drop_unanswered) {
        if (reads == drop_after_reads) {
          return {grpc::StatusCode::UNAVAILABLE, "replica going away"};
        }
        continue;  // read, never answered
      }
      if (id == abort_at) {
        return {grpc::StatusCode::RESOURCE_EXHAUSTED, "too much"};
      }
      std::this_thread::sleep_for(delay);
      tof::v1::DepthResult result;
      result.set_frame_id(id);
      result.set_calibration_version(7);
      if (fail_every > 0 && id % fail_every == 0) {
        result.set_status_code(grpc::StatusCode::INVALID_ARGUMENT);
        result.set_error_message("bad frame");
      }
      if (hang) continue;
      if (hold_results) {
        held.push_back(std::move(result));
      } else {
        stream->Write(result);
      }
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      half_closed_at_ = std::chrono::steady_clock::now();
    }
    if (hang) {
      while (!context->IsCancelled()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      return {grpc::StatusCode::CANCELLED, "cancelled"};
    }
    for (const tof::v1::DepthResult& result : held) stream->Write(result);
    return grpc::Status::OK;
  }

  std::atomic<int> open_{0};

 public:
  std::vector<tof::v1::StreamConfig> configs() {
    std::lock_guard<std::mutex> lock(mu_);
    return configs_;
  }
  std::vector<std::uint64_t> frames_read() {
    std::lock_guard<std::mutex> lock(mu_);
    return frames_read_;
  }
  // From the last frame read to the client's half-close, on the last stream.
  double seconds_from_last_frame_to_half_close() {
    std::lock_guard<std::mutex> lock(mu_);
    return std::chrono::duration<double>(half_closed_at_ - last_frame_read_at_)
        .count();
  }

 private:
  std::mutex mu_;
  std::vector<tof::v1::StreamConfig> configs_;
  std::vector<std::uint64_t> frames_read_;
  std::chrono::steady_clock::time_point last_frame_read_at_{};
  std::chrono::steady_clock::time_point half_closed_at_{};
};

class FakeServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    grpc::ServerBuilder builder;
    builder.AddListeningPort(
        "127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    builder.RegisterService(&service_);
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    ASSERT_GT(port_, 0);
    channel_ = grpc::CreateChannel("127.0.0.1:" + std::to_string(port_),
                                   grpc::InsecureChannelCredentials());
    stub_ = tof::v1::Reconstruction::NewStub(channel_);
  }
  void TearDown() override { server_->Shutdown(); }

  // `count` frames with ids 100, 101, ...
  static FrameSource Frames(std::uint64_t count) {
    return [count](std::uint64_t i, tof::v1::RawFrame* f) -> StatusOr<bool> {
      if (i >= count) return false;
      f->set_frame_id(100 + i);
      return true;
    };
  }

  FakeReconstruction service_;
  int port_ = 0;
  std::unique_ptr<grpc::Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<tof::v1::Reconstruction::Stub> stub_;
};

}  // namespace tof::client
