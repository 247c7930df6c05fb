// In-process tests of tof-server's Reconstruction service: ordering,
// per-frame errors, requests that do not parse, configuration errors,
// message size limits,
// cancellation, deadlines, backpressure, the unary RPC (also with polishing
// settings), health checking and reflection. Shutdown and admission have
// their own files (server_shutdown_test.cc, server_admission_test.cc).

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <prometheus/metric_family.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <thread>

#include "grpc/health/v1/health.grpc.pb.h"
#include "service/bad_stream_configs.h"
#include "service/server_fixture.h"
#include "tof/wire/array_codec.h"
#include "tof/wire/depth_result_codec.h"
#include "tof_testing/reflection_subset.pb.h"

namespace tof::testing {
namespace {

constexpr int kRows = 16;  // subpixels: 4 x 4 macro-pixels
constexpr int kCols = 24;  // 6 macro-pixel columns
constexpr double kDepthToleranceM = 1e-3;

using Stream =
    grpc::ClientReaderWriter<v1::ReconstructRequest, v1::DepthResult>;

class ServerTest : public InProcessServerTest {
 protected:
  void SetUp() override { Restart(TestOptions(dir_)); }

  // Checks a successful result of MakeFrame(id, kRows, kCols, two paths).
  static void ExpectTwoPathResult(const v1::DepthResult& r, std::uint64_t id) {
    ASSERT_EQ(r.status_code(), 0) << r.error_message();
    EXPECT_EQ(r.frame_id(), id);
    EXPECT_EQ(r.capture_time_ns(),
              static_cast<std::int64_t>(1'000'000 * id + 7));
    EXPECT_EQ(r.method(), v1::METHOD_MATRIX_PENCIL);
    StatusOr<DepthMaps> maps = wire::DepthMapsFromProto(r);
    ASSERT_TRUE(maps.ok()) << maps.status().ToString();
    ASSERT_EQ(maps->rows, kRows / 4);
    ASSERT_EQ(maps->cols, kCols / 4);
    ASSERT_EQ(maps->max_paths, 2);
    for (int row = 0; row < maps->rows; ++row) {
      for (int col = 0; col < maps->cols; ++col) {
        const std::size_t i = static_cast<std::size_t>(row) * maps->cols + col;
        ASSERT_EQ(maps->path_count[i], 2);
        EXPECT_NEAR(
            maps->depth(0, row, col), NearDepth(id, row, col), kDepthToleranceM)
            << "frame " << id << " pixel " << row << "," << col;
        EXPECT_NEAR(maps->depth(1, row, col), kFarDepthM, kDepthToleranceM);
        EXPECT_NEAR(maps->amplitude[i], kNearAmplitude, 0.5);
        EXPECT_NEAR(
            maps->amplitude[maps->plane_size() + i], kFarAmplitude, 0.5);
        EXPECT_LT(maps->residual[i], 1e-3);
      }
    }
    EXPECT_GT(r.timings().total_seconds(), 0.0);
    EXPECT_GT(r.timings().estimate_seconds(), 0.0);
    EXPECT_GE(r.timings().total_seconds(), r.timings().queue_wait_seconds());
  }

  static constexpr int kFrames = 24;

  // Streams kFrames frames and checks every result, in order, and that the
  // stream's bookkeeping is back to zero after.
  void ExpectStreamAnswersEveryFrameInOrder() {
    grpc::ClientContext context;
    std::unique_ptr<Stream> stream = stub_->Reconstruct(&context);
    std::thread writer([&] {
      ASSERT_TRUE(stream->Write(ConfigRequest(MakeConfig(kRows, kCols))));
      for (int i = 0; i < kFrames; ++i) {
        ASSERT_TRUE(
            stream->Write(FrameRequest(MakeFrame(100 + i, kRows, kCols))));
      }
      stream->WritesDone();
    });
    v1::DepthResult result;
    int received = 0;
    while (stream->Read(&result)) {
      ExpectTwoPathResult(result, 100 + received);
      ++received;
    }
    writer.join();
    const grpc::Status status = stream->Finish();
    EXPECT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(received, kFrames);
    EXPECT_LE(server_->stats().peak_stream_in_flight.load(),
              static_cast<std::int64_t>(options_.max_in_flight));
    EXPECT_EQ(server_->metrics().frames_ok().Value(), kFrames);
    EXPECT_EQ(server_->metrics().macropixels_ok().Value(),
              kFrames * (kRows / 4) * (kCols / 4));
    EXPECT_TRUE(WaitFor([&] { return server_->stats().live_streams == 0; }));
    EXPECT_EQ(server_->metrics().frames_in_flight().Value(), 0);
    EXPECT_EQ(server_->metrics().active_streams().Value(), 0);
  }
};

// Small frames are reconstructed on the gRPC thread that read them.
TEST_F(ServerTest, StreamedFramesComeBackCompleteAndInOrder) {
  ASSERT_GE(server::InlineFrameSubpixels(options_, options_.workers),
            static_cast<std::size_t>(kRows * kCols));
  ExpectStreamAnswersEveryFrameInOrder();
  EXPECT_EQ(server_->stats().frames_inline.load(), kFrames);
}

// The same on the worker pool, split over it (as large frames are).
TEST_F(ServerTest, StreamedFramesOnThePoolComeBackCompleteAndInOrder) {
  server::ServerOptions o = TestOptions(dir_);
  o.inline_frame_subpixels = 0;
  Restart(o);
  ExpectStreamAnswersEveryFrameInOrder();
  EXPECT_EQ(server_->stats().frames_inline.load(), 0);
}

TEST_F(ServerTest, MalformedFramesGetTheirOwnErrorAndTheStreamGoesOn) {
  grpc::ClientContext context;
  std::unique_ptr<Stream> stream = stub_->Reconstruct(&context);
  ASSERT_TRUE(stream->Write(ConfigRequest(MakeConfig(kRows, kCols))));
  ASSERT_TRUE(stream->Write(FrameRequest(MakeFrame(0, kRows, kCols))));
  v1::RawFrame wrong_dtype = MakeFrame(1, kRows, kCols);
  wrong_dtype.mutable_samples()->set_dtype(v1::DTYPE_UINT8);
  ASSERT_TRUE(stream->Write(FrameRequest(wrong_dtype)));
  v1::RawFrame wrong_shape = MakeFrame(2, kRows, kCols + 4);
  ASSERT_TRUE(stream->Write(FrameRequest(wrong_shape)));
  v1::RawFrame nan_sample = MakeFrame(3, kRows, kCols);
  const float nan = std::nanf("");
  std::memcpy(nan_sample.mutable_samples()->mutable_data()->data() + 4 * 50,
              &nan,
              sizeof(nan));
  ASSERT_TRUE(stream->Write(FrameRequest(nan_sample)));
  v1::RawFrame truncated = MakeFrame(4, kRows, kCols);
  truncated.mutable_samples()->mutable_data()->resize(100);
  ASSERT_TRUE(stream->Write(FrameRequest(truncated)));
  ASSERT_TRUE(stream->Write(v1::ReconstructRequest()));  // neither kind
  ASSERT_TRUE(stream->Write(FrameRequest(MakeFrame(6, kRows, kCols))));
  stream->WritesDone();

  std::vector<v1::DepthResult> results;
  v1::DepthResult r;
  while (stream->Read(&r)) results.push_back(r);
  EXPECT_TRUE(stream->Finish().ok());
  ASSERT_EQ(results.size(), 7u);
  ExpectTwoPathResult(results[0], 0);
  const struct {
    std::uint64_t id;
    const char* message;
  } errors[] = {
      {1,
       "frame.samples: expected dtype FLOAT32 (or UINT16 / INT16 ADC codes), "
       "got UINT8"},
      {2, "frame.samples: shape [16, 28, 4] != expected [16, 24, 4]"},
      {3, ""},  // decode's NaN message (names the subpixel)
      {4,
       "frame.samples: shape [16, 24, 4] of FLOAT32 needs 6144 bytes, got 100"},
      {0, "request: carries neither config nor frame"},
  };
  for (int i = 0; i < 5; ++i) {
    const v1::DepthResult& e = results[1 + i];
    EXPECT_EQ(e.status_code(),
              static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT))
        << i;
    EXPECT_EQ(e.frame_id(), errors[i].id);
    EXPECT_NE(e.error_message().find(errors[i].message), std::string::npos)
        << e.error_message();
    EXPECT_FALSE(e.error_message().empty());
    EXPECT_EQ(e.depth_m().data().size(), 0u);
  }
  ExpectTwoPathResult(results[6], 6);
  EXPECT_EQ(server_->metrics().frames_error().Value(), 5);
  EXPECT_EQ(server_->metrics().frames_ok().Value(), 2);
}

class BadConfigTest : public ServerTest,
                      public ::testing::WithParamInterface<BadStreamConfig> {};

TEST_P(BadConfigTest, EndsTheStreamWithInvalidArgumentNamingTheField) {
  v1::StreamConfig config = ValidConfig();
  GetParam().mutate(&config);
  grpc::ClientContext context;
  std::unique_ptr<Stream> stream = stub_->Reconstruct(&context);
  stream->Write(ConfigRequest(config));
  stream->Write(FrameRequest(MakeFrame(0, 8, 12)));
  v1::DepthResult r;
  EXPECT_FALSE(stream->Read(&r));
  const grpc::Status status = stream->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find(GetParam().message), std::string::npos)
      << status.error_message();
  // The same check through the unary RPC.
  v1::ReconstructFrameRequest request;
  *request.mutable_config() = config;
  *request.mutable_frame() = MakeFrame(0, 8, 12);
  grpc::ClientContext unary_context;
  v1::DepthResult unary;
  const grpc::Status unary_status =
      stub_->ReconstructFrame(&unary_context, request, &unary);
  EXPECT_EQ(unary_status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(unary_status.error_message().find(GetParam().message),
            std::string::npos)
      << unary_status.error_message();
}

INSTANTIATE_TEST_SUITE_P(EveryField,
                         BadConfigTest,
                         ::testing::ValuesIn(kBadStreamConfigs),
                         [](const auto& info) { return info.param.name; });

grpc::Status RunStreamExpectingNoResult(
    v1::Reconstruction::Stub* stub,
    const std::vector<v1::ReconstructRequest>& requests) {
  grpc::ClientContext context;
  std::unique_ptr<Stream> stream = stub->Reconstruct(&context);
  for (const auto& r : requests) stream->Write(r);
  stream->WritesDone();
  v1::DepthResult result;
  while (stream->Read(&result)) {
  }
  return stream->Finish();
}

// A Reconstruct stream written as raw messages (so a request that does not
// parse can be sent); returns the results it received and its status.
grpc::Status RawStream(grpc::Channel* channel,
                       const std::vector<grpc::ByteBuffer>& requests,
                       std::vector<v1::DepthResult>* results) {
  grpc::GenericStub stub(channel->shared_from_this());
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(20));
  const auto wait = [&cq] {
    void* tag = nullptr;
    bool ok = false;
    EXPECT_TRUE(cq.Next(&tag, &ok));
    return ok;
  };
  std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call =
      stub.PrepareCall(&context, "/tof.v1.Reconstruction/Reconstruct", &cq);
  call->StartCall(nullptr);
  EXPECT_TRUE(wait());
  for (const grpc::ByteBuffer& request : requests) {
    call->Write(request, nullptr);
    if (!wait()) break;  // the server ended the stream
  }
  call->WritesDone(nullptr);
  wait();
  for (;;) {
    grpc::ByteBuffer bytes;
    call->Read(&bytes, nullptr);
    if (!wait()) break;
    v1::DepthResult result;
    EXPECT_TRUE(
        grpc::SerializationTraits<v1::DepthResult>::Deserialize(&bytes, &result)
            .ok());
    results->push_back(std::move(result));
  }
  grpc::Status status;
  call->Finish(&status, nullptr);
  EXPECT_TRUE(wait());
  cq.Shutdown();
  return status;
}

TEST_F(ServerTest, ARequestThatDoesNotParseGetsItsOwnErrorAndTheStreamGoesOn) {
  std::vector<v1::DepthResult> results;
  const grpc::Status status =
      RawStream(channel_.get(),
                {MessageBytes(ConfigRequest(MakeConfig(kRows, kCols))),
                 MessageBytes(FrameRequest(MakeFrame(0, kRows, kCols))),
                 MessageBytes(kUnparseableMessage),
                 MessageBytes(FrameRequest(MakeFrame(2, kRows, kCols)))},
                &results);
  EXPECT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(results.size(), 3u);
  ExpectTwoPathResult(results[0], 0);
  EXPECT_EQ(results[1].status_code(),
            static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_EQ(
      results[1].error_message(),
      "request: 4 bytes that do not parse as a tof.v1.ReconstructRequest");
  ExpectTwoPathResult(results[2], 2);
  EXPECT_EQ(server_->metrics().frames_error().Value(), 1);
  EXPECT_EQ(server_->metrics().frames_ok().Value(), 2);
}

TEST_F(ServerTest, AFirstRequestThatDoesNotParseEndsTheStream) {
  std::vector<v1::DepthResult> results;
  const grpc::Status status =
      RawStream(channel_.get(),
                {MessageBytes(kUnparseableMessage),
                 MessageBytes(FrameRequest(MakeFrame(1, kRows, kCols)))},
                &results);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(),
            "request: 4 bytes that do not parse as a tof.v1.ReconstructRequest "
            "(the stream's first request)");
  EXPECT_TRUE(results.empty());
}

TEST_F(ServerTest, AUnaryRequestThatDoesNotParseGetsInvalidArgument) {
  const grpc::Status status = RawUnaryRpc(
      channel_, "/tof.v1.Reconstruction/ReconstructFrame", kUnparseableMessage);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(
      status.error_message(),
      "request: 4 bytes that do not parse as a tof.v1.ReconstructFrameRequest");
}

TEST_F(ServerTest, ProtocolErrorsEndTheStream) {
  // A frame before any configuration.
  grpc::Status s = RunStreamExpectingNoResult(
      stub_.get(), {FrameRequest(MakeFrame(0, 8, 12))});
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("first request"), std::string::npos);
  // A second configuration.
  s = RunStreamExpectingNoResult(
      stub_.get(),
      {ConfigRequest(ValidConfig()), ConfigRequest(ValidConfig())});
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("config: sent again"), std::string::npos);
  // An unknown calibration.
  v1::StreamConfig config = ValidConfig();
  config.set_calibration_id("absent");
  config.add_refinements(v1::REFINEMENT_IRF);
  s = RunStreamExpectingNoResult(stub_.get(), {ConfigRequest(config)});
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(s.error_message().find("config.calibration_id"), std::string::npos);
  // A frame bigger than the message limit allows is refused at config time.
  config = MakeConfig(4096, 4096);
  s = RunStreamExpectingNoResult(stub_.get(), {ConfigRequest(config)});
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find(
                "config.sensor: a 4096x4096 frame needs 256.0 MiB"),
            std::string::npos)
      << s.error_message();
  // An empty stream is fine.
  s = RunStreamExpectingNoResult(stub_.get(), {});
  EXPECT_TRUE(s.ok()) << s.error_message();
  EXPECT_GE(server_->metrics().registry()->Collect().size(), 9u);
}

// Reconstruction needs no token: the server bounds what one frame may cost.
TEST_F(ServerTest, CadzowWorkAboveTheServersLimitIsRefusedAtConfiguration) {
  server::ServerOptions o = TestOptions(dir_);
  o.max_cadzow_pixel_iterations = 24 * 15;  // 24 macro-pixels x 15 iterations
  Restart(o);
  v1::StreamConfig config = MakeConfig(kRows, kCols);
  config.add_refinements(v1::REFINEMENT_CADZOW);
  config.set_cadzow_iterations(15);
  std::vector<v1::DepthResult> results;
  // At the limit: served.
  grpc::ClientContext context;
  std::unique_ptr<Stream> stream = stub_->Reconstruct(&context);
  ASSERT_TRUE(stream->Write(ConfigRequest(config)));
  ASSERT_TRUE(stream->Write(FrameRequest(MakeFrame(0, kRows, kCols))));
  stream->WritesDone();
  v1::DepthResult r;
  ASSERT_TRUE(stream->Read(&r));
  EXPECT_EQ(r.status_code(), 0) << r.error_message();
  EXPECT_TRUE(stream->Finish().ok());
  // One iteration more: refused, naming the field, the work and the flag.
  config.set_cadzow_iterations(16);
  const grpc::Status s =
      RunStreamExpectingNoResult(stub_.get(), {ConfigRequest(config)});
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(s.error_message(),
            "config.cadzow_iterations: 16 iterations on 24 macro-pixels are "
            "384 pixel-iterations per frame, more than this server's limit of "
            "360 (--max-cadzow-pixel-iterations)");
}

TEST_F(ServerTest, OversizeMessagesGetResourceExhausted) {
  server::ServerOptions small = TestOptions(dir_);
  small.max_message_bytes = 1 * server::kMebibyte;
  Restart(small);
  // 512 x 512 four-tap float32 = 4 MiB > 1 MiB.
  grpc::ClientContext context;
  std::unique_ptr<Stream> stream = stub_->Reconstruct(&context);
  ASSERT_TRUE(stream->Write(ConfigRequest(MakeConfig(kRows, kCols))));
  v1::RawFrame big;
  ASSERT_TRUE(wire::PackFloat32(std::vector<float>(512 * 512 * 4),
                                {512, 512, 4},
                                big.mutable_samples())
                  .ok());
  stream->Write(FrameRequest(big));
  stream->WritesDone();
  v1::DepthResult r;
  while (stream->Read(&r)) {
  }
  grpc::Status status = stream->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << status.error_message();

  v1::ReconstructFrameRequest request;
  *request.mutable_config() = MakeConfig(kRows, kCols);
  *request.mutable_frame() = big;
  grpc::ClientContext unary_context;
  status = stub_->ReconstructFrame(&unary_context, request, &r);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(WaitFor([&] { return server_->stats().live_streams == 0; }));
}

TEST_F(ServerTest, DefaultMessageLimitCarriesA1024x1024Frame) {
  server::ServerOptions o = TestOptions(dir_);
  o.max_message_bytes = server::ServerOptions().max_message_bytes;  // default
  Restart(o);
  EXPECT_EQ(o.max_message_bytes, 64 * server::kMebibyte);
  // Only the size matters here: baseline keeps the work small.
  v1::ReconstructFrameRequest request;
  *request.mutable_config() = MakeConfig(1024, 1024, v1::METHOD_BASELINE, 1);
  *request.mutable_frame() = MakeFrame(5, 1024, 1024, /*two_paths=*/false);
  EXPECT_EQ(request.frame().samples().data().size(), 16u * server::kMebibyte);
  grpc::ClientContext context;
  v1::DepthResult r;
  const grpc::Status status = stub_->ReconstructFrame(&context, request, &r);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(r.status_code(), 0) << r.error_message();
  StatusOr<DepthMaps> maps = wire::DepthMapsFromProto(r);
  ASSERT_TRUE(maps.ok());
  EXPECT_EQ(maps->rows, 256);
  EXPECT_NEAR(maps->depth(0, 10, 20), NearDepth(5, 10, 20), 1e-3);
}

TEST_F(ServerTest, CancelMidStreamFreesTheSession) {
  grpc::ClientContext context;
  std::unique_ptr<Stream> stream = stub_->Reconstruct(&context);
  ASSERT_TRUE(stream->Write(ConfigRequest(MakeConfig(kRows, kCols))));
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(stream->Write(FrameRequest(MakeFrame(i, kRows, kCols))));
  }
  v1::DepthResult r;
  ASSERT_TRUE(stream->Read(&r));
  ExpectTwoPathResult(r, 0);
  EXPECT_EQ(server_->stats().live_streams.load(), 1);
  context.TryCancel();
  while (stream->Read(&r)) {
  }
  EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_TRUE(WaitFor([&] { return server_->stats().live_streams == 0; }));
  EXPECT_EQ(server_->metrics().active_streams().Value(), 0);
  EXPECT_EQ(server_->metrics().frames_in_flight().Value(), 0);
}

// A frame of Cadzow at 1,000 iterations (the most a config may ask for) on
// 16,384 macro-pixels for the cancellation tests: without the cancellation
// checks it ran to its end in about 19 s here.
constexpr int kSlowRows = 512;
constexpr int kSlowCols = 512;
v1::StreamConfig SlowCadzowConfig() {
  v1::StreamConfig config = MakeConfig(kSlowRows, kSlowCols);
  config.add_refinements(v1::REFINEMENT_CADZOW);
  config.set_cadzow_iterations(1000);
  return config;
}
server::ServerOptions SlowCadzowOptions(const TempDir& dir) {
  server::ServerOptions o = TestOptions(dir);
  o.max_cadzow_pixel_iterations = 16384 * 1000;
  return o;
}

// Cancelling stops the frame that is running, not only the frames after
// it: the stream's session is gone within 3 s, where running the frame to
// its end takes about 19 s. The cancelled frame is in no frame counter.
TEST_F(ServerTest, CancelStopsTheFrameThatIsRunning) {
  Restart(SlowCadzowOptions(dir_));
  grpc::ClientContext context;
  std::unique_ptr<Stream> stream = stub_->Reconstruct(&context);
  ASSERT_TRUE(stream->Write(ConfigRequest(SlowCadzowConfig())));
  ASSERT_TRUE(stream->Write(FrameRequest(MakeFrame(0, kSlowRows, kSlowCols))));
  ASSERT_TRUE(WaitFor(
      [&] { return server_->metrics().frames_in_flight().Value() == 1; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // running
  context.TryCancel();
  v1::DepthResult r;
  while (stream->Read(&r)) {
  }
  EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_TRUE(WaitFor([&] { return server_->stats().live_streams == 0; },
                      std::chrono::seconds(3)));
  EXPECT_EQ(server_->metrics().frames_in_flight().Value(), 0);
  EXPECT_EQ(server_->metrics().frames_ok().Value(), 0);
  EXPECT_EQ(server_->metrics().frames_error().Value(), 0);
}

// The same for a unary call whose deadline passes: the call ends CANCELLED
// on the server (counted) within 3 s of the deadline.
TEST_F(ServerTest, DeadlineStopsAUnaryFrameThatIsRunning) {
  Restart(SlowCadzowOptions(dir_));
  v1::ReconstructFrameRequest request;
  *request.mutable_config() = SlowCadzowConfig();
  *request.mutable_frame() = MakeFrame(0, kSlowRows, kSlowCols);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::milliseconds(300));
  v1::DepthResult r;
  const grpc::Status status = stub_->ReconstructFrame(&context, request, &r);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_TRUE(WaitFor(
      [&] {
        return RpcErrors(server_->metrics(), "ReconstructFrame", "CANCELLED") ==
               1;
      },
      std::chrono::seconds(3)));
  EXPECT_EQ(server_->metrics().frames_ok().Value(), 0);
  EXPECT_EQ(server_->metrics().frames_error().Value(), 0);
}

TEST_F(ServerTest, DeadlineEndsTheStreamAndFreesTheSession) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::milliseconds(500));
  std::unique_ptr<Stream> stream = stub_->Reconstruct(&context);
  ASSERT_TRUE(stream->Write(ConfigRequest(MakeConfig(kRows, kCols))));
  ASSERT_TRUE(stream->Write(FrameRequest(MakeFrame(0, kRows, kCols))));
  v1::DepthResult r;
  ASSERT_TRUE(stream->Read(&r));
  // Keep the stream open without writes until the deadline passes.
  while (stream->Read(&r)) {
  }
  EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_TRUE(WaitFor([&] { return server_->stats().live_streams == 0; }));
  EXPECT_EQ(server_->metrics().active_streams().Value(), 0);
}

TEST_F(ServerTest, BackpressureBoundsFramesInFlightWithASlowReader) {
  // Results big enough (86 kB) that the transport cannot buffer many, and
  // no BDP probing, so the client's receive window stays at 64 kB.
  constexpr int kBigRows = 256;
  constexpr int kBigCols = 256;
  constexpr int kFrames = 40;
  server::ServerOptions o = TestOptions(dir_);
  o.max_in_flight = 3;
  Restart(o);
  auto channel = Connect(server_->port(), 64 << 20, /*bdp_probe=*/false);
  auto stub = v1::Reconstruction::NewStub(channel);
  const v1::RawFrame frame = MakeFrame(0, kBigRows, kBigCols);
  grpc::ClientContext context;
  std::unique_ptr<Stream> stream = stub->Reconstruct(&context);
  std::atomic<int> written{0};
  std::thread writer([&] {
    if (!stream->Write(ConfigRequest(MakeConfig(kBigRows, kBigCols)))) return;
    for (int i = 0; i < kFrames; ++i) {
      v1::RawFrame f = frame;
      f.set_frame_id(i);
      if (!stream->Write(FrameRequest(std::move(f)))) return;
      written.fetch_add(1);
    }
    stream->WritesDone();
  });
  // Nobody reads: the server must stop reading after a few frames.
  std::int64_t last = -1;
  ASSERT_TRUE(WaitFor(
      [&] {
        const std::int64_t now = server_->stats().frames_read.load();
        const bool stable = now == last && now > 0;
        last = now;
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        return stable;
      },
      std::chrono::seconds(15)));
  const std::int64_t read_while_stalled = server_->stats().frames_read.load();
  RecordProperty("frames_read_while_stalled",
                 static_cast<int>(read_while_stalled));
  RecordProperty("frames_written_while_stalled", written.load());
  // max_in_flight unanswered frames, plus the few results the transport
  // holds (each 86 kB against a 64 kB window).
  EXPECT_LE(read_while_stalled, o.max_in_flight + 4);
  EXPECT_LT(written.load(), kFrames);
  EXPECT_LE(server_->metrics().frames_in_flight().Value(), o.max_in_flight);
  EXPECT_LE(server_->stats().peak_stream_in_flight.load(), o.max_in_flight);

  // Now read everything: all frames arrive, in order.
  v1::DepthResult r;
  int received = 0;
  while (stream->Read(&r)) {
    ASSERT_EQ(r.status_code(), 0) << r.error_message();
    EXPECT_EQ(r.frame_id(), static_cast<std::uint64_t>(received));
    ++received;
  }
  writer.join();
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_EQ(received, kFrames);
  EXPECT_LE(server_->stats().peak_stream_in_flight.load(), o.max_in_flight);
}

TEST_F(ServerTest, StreamMayAskForFewerFramesInFlight) {
  v1::StreamConfig config = MakeConfig(kRows, kCols);
  config.set_max_in_flight(1);
  grpc::ClientContext context;
  std::unique_ptr<Stream> stream = stub_->Reconstruct(&context);
  ASSERT_TRUE(stream->Write(ConfigRequest(config)));
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(stream->Write(FrameRequest(MakeFrame(i, kRows, kCols))));
  }
  stream->WritesDone();
  v1::DepthResult r;
  int n = 0;
  while (stream->Read(&r)) ExpectTwoPathResult(r, n++);
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_EQ(n, 6);
  EXPECT_EQ(server_->stats().peak_stream_in_flight.load(), 1);
}

TEST_F(ServerTest, UnaryReconstructFrame) {
  v1::ReconstructFrameRequest request;
  *request.mutable_config() = MakeConfig(kRows, kCols);
  *request.mutable_frame() = MakeFrame(42, kRows, kCols);
  grpc::ClientContext context;
  v1::DepthResult r;
  ASSERT_TRUE(stub_->ReconstructFrame(&context, request, &r).ok());
  ExpectTwoPathResult(r, 42);

  request.mutable_frame()->mutable_samples()->set_dtype(v1::DTYPE_FLOAT64);
  grpc::ClientContext context2;
  ASSERT_TRUE(stub_->ReconstructFrame(&context2, request, &r).ok());
  EXPECT_EQ(r.status_code(),
            static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_NE(r.error_message().find("frame.samples: expected dtype FLOAT32 (or "
                                   "UINT16 / INT16 ADC codes), got FLOAT64"),
            std::string::npos);
  EXPECT_EQ(r.frame_id(), 42u);

  // A calibration id without a refinement that uses one is not looked up,
  // and the result names no calibration (none was applied).
  request = v1::ReconstructFrameRequest();
  *request.mutable_config() = MakeConfig(kRows, kCols);
  request.mutable_config()->set_calibration_id("absent");
  *request.mutable_frame() = MakeFrame(43, kRows, kCols);
  grpc::ClientContext context3;
  ASSERT_TRUE(stub_->ReconstructFrame(&context3, request, &r).ok());
  ExpectTwoPathResult(r, 43);
  EXPECT_EQ(r.calibration_id(), "");

  request.clear_config();
  grpc::ClientContext context4;
  const grpc::Status no_config =
      stub_->ReconstructFrame(&context4, request, &r);
  EXPECT_EQ(no_config.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(no_config.error_message(),
            "config: absent; a ReconstructFrame request carries its "
            "configuration and one frame");
}

TEST_F(ServerTest, PolishSettingsReachTheStream) {
  // Polishing as plain local descent (no restarts): accepted, and it answers
  // with the same exact depths on noise-free frames.
  v1::ReconstructFrameRequest request;
  *request.mutable_config() = MakeConfig(kRows, kCols);
  request.mutable_config()->add_refinements(v1::REFINEMENT_POLISH);
  request.mutable_config()->mutable_polish()->set_residual_restarts(0);
  *request.mutable_frame() = MakeFrame(7, kRows, kCols);
  grpc::ClientContext context;
  v1::DepthResult r;
  const grpc::Status status = stub_->ReconstructFrame(&context, request, &r);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ExpectTwoPathResult(r, 7);
  ASSERT_EQ(r.refinements_size(), 1);
  EXPECT_EQ(r.refinements(0), v1::REFINEMENT_POLISH);
}

// On noisy frames polishing moves the depths; the service's answer must be
// the pipeline's with the stream's polish settings, not the bare pencil's.
TEST_F(ServerTest, PolishThroughTheServiceRefitsNoisyFrames) {
  constexpr int rows = 32, cols = 32;
  std::vector<float> samples =
      SyntheticSamples(rows, cols, SampleLayout::kFourTap, [](int r, int c) {
        return std::vector<ScenePath>{{3.0 + 0.1 * r + 0.05 * c, 400},
                                      {11.0, 200}};
      });
  std::mt19937_64 rng(20261225);
  std::normal_distribution<float> noise(0.0f, 4.0f);
  for (float& v : samples) v += noise(rng);
  v1::StreamConfig config = MakeConfig(rows, cols);
  config.add_refinements(v1::REFINEMENT_POLISH);
  config.mutable_polish()->set_max_iterations(12);

  const auto reconstruct = [&](const v1::StreamConfig& c) {
    v1::ReconstructFrameRequest request;
    *request.mutable_config() = c;
    EXPECT_TRUE(
        wire::RawFrameToProto({rows, cols, SampleLayout::kFourTap, samples},
                              3,
                              4,
                              request.mutable_frame())
            .ok());
    grpc::ClientContext context;
    v1::DepthResult r;
    const grpc::Status status = stub_->ReconstructFrame(&context, request, &r);
    EXPECT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(r.status_code(), 0) << r.error_message();
    StatusOr<DepthMaps> maps = wire::DepthMapsFromProto(r);
    EXPECT_TRUE(maps.ok()) << maps.status().ToString();
    return maps.ok() ? *maps : DepthMaps{};
  };
  const DepthMaps polished = reconstruct(config);
  v1::StreamConfig bare = config;
  bare.clear_refinements();
  bare.clear_polish();
  const DepthMaps unpolished = reconstruct(bare);

  // The same frame through a local pipeline with the same settings.
  StatusOr<wire::StreamSettings> settings =
      wire::StreamSettingsFromProto(config);
  ASSERT_TRUE(settings.ok()) << settings.status().ToString();
  EXPECT_EQ(settings->pipeline.polish.max_iterations, 12);
  StatusOr<std::unique_ptr<Pipeline>> local =
      Pipeline::Create(settings->pipeline, nullptr);
  ASSERT_TRUE(local.ok()) << local.status().ToString();
  DepthMaps expected;
  ASSERT_TRUE((*local)
                  ->Run({rows, cols, SampleLayout::kFourTap, samples},
                        nullptr,
                        &expected)
                  .ok());

  ASSERT_EQ(polished.depth_m.size(), expected.depth_m.size());
  ASSERT_EQ(polished.depth_m.size(), unpolished.depth_m.size());
  int moved = 0;
  for (std::size_t i = 0; i < polished.depth_m.size(); ++i) {
    if (std::isnan(expected.depth_m[i])) {
      EXPECT_TRUE(std::isnan(polished.depth_m[i])) << "entry " << i;
      continue;
    }
    EXPECT_FLOAT_EQ(polished.depth_m[i], expected.depth_m[i]) << "entry " << i;
    if (std::abs(polished.depth_m[i] - unpolished.depth_m[i]) > 1e-5f) ++moved;
  }
  // Polishing refits (nearly) every path of every noisy pixel.
  EXPECT_GT(moved, static_cast<int>(polished.depth_m.size()) / 2);
}

TEST_F(ServerTest, OtherMethodsAndLayouts) {
  // Differential layout, IDFT, one path per pixel.
  constexpr int rows = 8, cols = 8;
  v1::StreamConfig config = MakeConfig(rows, cols, v1::METHOD_IDFT, 1);
  config.mutable_sensor()->set_layout(v1::SAMPLE_LAYOUT_DIFFERENTIAL);
  const std::vector<float> samples = SyntheticSamples(
      rows, cols, SampleLayout::kDifferential, [](int r, int c) {
        return std::vector<ScenePath>{{5.0 + r + c, 50}};
      });
  v1::ReconstructFrameRequest request;
  *request.mutable_config() = config;
  ASSERT_TRUE(
      wire::RawFrameToProto({rows, cols, SampleLayout::kDifferential, samples},
                            1,
                            2,
                            request.mutable_frame())
          .ok());
  grpc::ClientContext context;
  v1::DepthResult r;
  ASSERT_TRUE(stub_->ReconstructFrame(&context, request, &r).ok());
  ASSERT_EQ(r.status_code(), 0) << r.error_message();
  EXPECT_EQ(r.method(), v1::METHOD_IDFT);
  StatusOr<DepthMaps> maps = wire::DepthMapsFromProto(r);
  ASSERT_TRUE(maps.ok());
  // IDFT with lambda = 1000 resolves 37.47 m / 16000 = 2.3 mm steps.
  EXPECT_NEAR(maps->depth(0, 1, 0), 6.0, 5e-3);
  EXPECT_NEAR(maps->depth(0, 1, 1), 7.0, 5e-3);
}

TEST_F(ServerTest, HealthIsServingAndReflectionListsTheServices) {
  auto health = grpc::health::v1::Health::NewStub(channel_);
  for (const char* service :
       {"", "tof.v1.Reconstruction", "tof.v1.CalibrationService"}) {
    grpc::ClientContext context;
    grpc::health::v1::HealthCheckRequest request;
    request.set_service(service);
    grpc::health::v1::HealthCheckResponse response;
    ASSERT_TRUE(health->Check(&context, request, &response).ok()) << service;
    EXPECT_EQ(response.status(), grpc::health::v1::HealthCheckResponse::SERVING)
        << service;
  }

  const grpc::internal::RpcMethod method(
      "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
      grpc::internal::RpcMethod::BIDI_STREAMING,
      channel_);
  grpc::ClientContext context;
  std::unique_ptr<grpc::ClientReaderWriter<tof_testing::ReflectionRequest,
                                           tof_testing::ReflectionResponse>>
      stream(grpc::internal::ClientReaderWriterFactory<
             tof_testing::ReflectionRequest,
             tof_testing::ReflectionResponse>::Create(channel_.get(),
                                                      method,
                                                      &context));
  tof_testing::ReflectionRequest request;
  request.set_list_services("");
  ASSERT_TRUE(stream->Write(request));
  stream->WritesDone();
  tof_testing::ReflectionResponse response;
  ASSERT_TRUE(stream->Read(&response));
  std::set<std::string> names;
  for (const auto& s : response.list_services_response().service()) {
    names.insert(s.name());
  }
  EXPECT_TRUE(names.count("tof.v1.Reconstruction")) << names.size();
  EXPECT_TRUE(names.count("tof.v1.CalibrationService"));
  while (stream->Read(&response)) {
  }
  EXPECT_TRUE(stream->Finish().ok());
}

// A second server on a port in use fails to start, with the address in the
// error, instead of sharing the port's connections (SO_REUSEPORT).
TEST_F(ServerTest, ASecondServerOnTheSamePortFailsToStart) {
  TempDir other_dir;
  server::ServerOptions o = TestOptions(other_dir);
  o.listen = "127.0.0.1:" + std::to_string(server_->port());
  std::unique_ptr<server::TofServer> second;
  const Status s = server::TofServer::Start(o, &second);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find(o.listen), std::string::npos) << s.ToString();
  EXPECT_EQ(second, nullptr);
}

}  // namespace
}  // namespace tof::testing
