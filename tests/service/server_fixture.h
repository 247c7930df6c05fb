#pragma once
// In-process server fixture and request builders for the service tests.

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <future>
#include <memory>
#include <string>
#include <thread>

#include "service/synthetic_frame.h"
#include "service/test_dir.h"
#include "tof/server/tof_server.h"
#include "tof/v1/calibration.grpc.pb.h"
#include "tof/v1/reconstruction.grpc.pb.h"
#include "tof/wire/raw_frame_codec.h"

namespace tof::testing {

inline constexpr char kTestToken[] = "s3cret-token";

inline server::ServerOptions TestOptions(const TempDir& dir) {
  server::ServerOptions o;
  o.listen = "127.0.0.1:0";
  o.metrics_listen = "";
  o.calibration_store = "dir:" + dir.Sub("calibrations");
  o.token = kTestToken;
  o.workers = 2;
  o.max_in_flight = 4;
  o.max_message_bytes = 32 * server::kMebibyte;
  o.grace_period_s = 1;
  return o;
}

inline std::unique_ptr<server::TofServer> StartServer(
    const server::ServerOptions& options) {
  std::unique_ptr<server::TofServer> server;
  const Status s = server::TofServer::Start(options, &server);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return server;
}

inline std::shared_ptr<grpc::Channel> Connect(int port,
                                              int max_message_bytes = 64 << 20,
                                              bool bdp_probe = true) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(max_message_bytes);
  args.SetMaxSendMessageSize(max_message_bytes);
  if (!bdp_probe) args.SetInt(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  return grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port),
                                   grpc::InsecureChannelCredentials(),
                                   args);
}

// A TofServer in this process, with a channel and a Reconstruction stub to
// it. Restart replaces the server (and the connection) with one started
// from `options`; the derived test's SetUp decides the first options.
class InProcessServerTest : public ::testing::Test {
 protected:
  void Restart(const server::ServerOptions& options) {
    server_.reset();
    options_ = options;
    server_ = StartServer(options);
    ASSERT_NE(server_, nullptr);
    channel_ = Connect(server_->port());
    stub_ = v1::Reconstruction::NewStub(channel_);
  }

  TempDir dir_;
  server::ServerOptions options_;
  std::unique_ptr<server::TofServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Reconstruction::Stub> stub_;
};

// rows x cols subpixels, default plan and tile, FOUR_TAP.
inline v1::StreamConfig MakeConfig(int rows,
                                   int cols,
                                   v1::Method method = v1::METHOD_MATRIX_PENCIL,
                                   int max_paths = 2) {
  v1::StreamConfig c;
  c.mutable_sensor()->set_rows(static_cast<std::uint32_t>(rows));
  c.mutable_sensor()->set_cols(static_cast<std::uint32_t>(cols));
  c.mutable_sensor()->set_layout(v1::SAMPLE_LAYOUT_FOUR_TAP);
  c.set_method(method);
  c.set_max_paths(static_cast<std::uint32_t>(max_paths));
  return c;
}

// Near path of frame `id` at macro-pixel (r, c); far path 12 m, half as
// bright. Depths are distinct per frame so ordering errors show.
inline double NearDepth(std::uint64_t id, int r, int c) {
  return 2.0 + 0.05 * static_cast<double>(id % 50) + 0.1 * r + 0.07 * c;
}
inline constexpr double kFarDepthM = 12.0;
inline constexpr double kNearAmplitude = 400.0;
inline constexpr double kFarAmplitude = 200.0;

inline v1::RawFrame MakeFrame(
    std::uint64_t id,
    int rows,
    int cols,
    bool two_paths = true,
    const std::function<std::complex<double>(int)>& gain = {}) {
  const std::vector<float> samples = SyntheticSamples(
      rows,
      cols,
      SampleLayout::kFourTap,
      [&](int r, int c) {
        std::vector<ScenePath> p = {{NearDepth(id, r, c), kNearAmplitude}};
        if (two_paths) p.push_back({kFarDepthM, kFarAmplitude});
        return p;
      },
      MosaicTile::Default(),
      kDefaultBaseFrequencyHz,
      1000.0,
      gain);
  v1::RawFrame frame;
  const Status s =
      wire::RawFrameToProto({rows, cols, SampleLayout::kFourTap, samples},
                            id,
                            static_cast<std::int64_t>(1'000'000 * id + 7),
                            &frame);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return frame;
}

inline v1::ReconstructRequest ConfigRequest(const v1::StreamConfig& c) {
  v1::ReconstructRequest r;
  *r.mutable_config() = c;
  return r;
}
inline v1::ReconstructRequest FrameRequest(v1::RawFrame f) {
  v1::ReconstructRequest r;
  *r.mutable_frame() = std::move(f);
  return r;
}

// Polls `condition` every 10 ms for up to `timeout`.
inline bool WaitFor(
    const std::function<bool()>& condition,
    std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return condition();
}

inline void AddToken(grpc::ClientContext* context,
                     const std::string& token = kTestToken) {
  context->AddMetadata("authorization", "Bearer " + token);
}

// tof_rpc_errors_total{method, code} as the server's registry holds it
// (0 when that series does not exist).
inline double RpcErrors(server::Metrics& metrics,
                        const std::string& method,
                        const std::string& code) {
  for (const prometheus::MetricFamily& family : metrics.registry()->Collect()) {
    if (family.name != "tof_rpc_errors_total") continue;
    for (const prometheus::ClientMetric& metric : family.metric) {
      int matched = 0;
      for (const prometheus::ClientMetric::Label& label : metric.label) {
        matched += (label.name == "method" && label.value == method) ||
                   (label.name == "code" && label.value == code);
      }
      if (matched == 2) return metric.counter.value;
    }
  }
  return 0;
}

// A truncated tag: no protobuf message parses from it.
inline const std::string kUnparseableMessage = "\xff\xff\xff\xff";

// Bytes as one gRPC message.
inline grpc::ByteBuffer MessageBytes(const std::string& bytes) {
  grpc::Slice slice(bytes);
  return grpc::ByteBuffer(&slice, 1);
}

inline grpc::ByteBuffer MessageBytes(const google::protobuf::Message& message) {
  return MessageBytes(message.SerializeAsString());
}

// A unary call of `method` ("/tof.v1.Service/Method") with raw request
// bytes, with the test token; returns its status.
inline grpc::Status RawUnaryRpc(const std::shared_ptr<grpc::Channel>& channel,
                                const std::string& method,
                                const std::string& request_bytes,
                                bool with_token = true) {
  grpc::GenericStub stub(channel);
  grpc::ClientContext context;
  if (with_token) AddToken(&context);
  const grpc::ByteBuffer request = MessageBytes(request_bytes);
  grpc::ByteBuffer response;
  std::promise<grpc::Status> done;
  stub.UnaryCall(&context,
                 method,
                 grpc::StubOptions(),
                 &request,
                 &response,
                 [&done](grpc::Status s) { done.set_value(std::move(s)); });
  return done.get_future().get();
}

}  // namespace tof::testing
