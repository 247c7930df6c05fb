// Client-side load balancing (channel.h): a multi-address target spreads
// streams over every server round robin, each stream staying on one;
// pick_first keeps them all on one.

#include "tof/client/channel.h"

#include <memory>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "client/fake_reconstruction.h"
#include "tof/client/async_stream_runner.h"

namespace tof::client {
namespace {

class TwoServers : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int i = 0; i < 2; ++i) {
      grpc::ServerBuilder builder;
      builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(),
                               &ports_[i]);
      builder.RegisterService(&services_[i]);
      servers_[i] = builder.BuildAndStart();
      ASSERT_NE(servers_[i], nullptr);
    }
  }
  void TearDown() override {
    for (auto& s : servers_) s->Shutdown();
  }
  std::string ListTarget() const {
    return "ipv4:127.0.0.1:" + std::to_string(ports_[0]) +
           ",127.0.0.1:" + std::to_string(ports_[1]);
  }
  // 8 streams of 20 frames each through `options`; every frame must be
  // answered in order.
  void RunStreams(const ChannelOptions& options) {
    StatusOr<std::shared_ptr<grpc::Channel>> channel = MakeChannel(options);
    ASSERT_TRUE(channel.ok()) << channel.status().ToString();
    (*channel)->WaitForConnected(std::chrono::system_clock::now() +
                                 std::chrono::seconds(5));
    RunStreams(*channel);
  }
  void RunStreams(const std::shared_ptr<grpc::Channel>& channel) {
    auto stub = tof::v1::Reconstruction::NewStub(channel);
    std::vector<RequestSource> sources;
    for (int s = 0; s < 8; ++s) {
      sources.push_back(RequestsFromFrames(
          [](std::uint64_t i, tof::v1::RawFrame* f) -> StatusOr<bool> {
            if (i >= 20) return false;
            f->set_frame_id(i);
            return true;
          }));
    }
    const std::vector<StreamRunReport> reports =
        RunReconstructStreamsAsync(*stub, {}, sources, {}, {});
    for (const StreamRunReport& r : reports) {
      EXPECT_TRUE(r.final_status.ok()) << r.final_status.error_message();
      EXPECT_EQ(r.ok, 20u);
      EXPECT_EQ(r.out_of_order, 0u);
    }
  }

  FakeReconstruction services_[2];
  int ports_[2] = {0, 0};
  std::unique_ptr<grpc::Server> servers_[2];
};

TEST_F(TwoServers, RoundRobinSpreadsStreamsOverEveryServer) {
  ChannelOptions options;
  options.target = ListTarget();
  EXPECT_EQ(EffectiveLbPolicy(options), "round_robin");
  StatusOr<std::shared_ptr<grpc::Channel>> channel = MakeChannel(options);
  ASSERT_TRUE(channel.ok()) << channel.status().ToString();
  // Round robin picks among the connections that are ready; the second
  // address may connect a little after the first. Warm up until both
  // have taken a stream, then count a round on that channel.
  for (int round = 0; round < 50 && (services_[0].streams == 0 ||
                                     services_[1].streams == 0);
       ++round) {
    RunStreams(*channel);
  }
  ASSERT_GT(services_[0].streams.load(), 0);
  ASSERT_GT(services_[1].streams.load(), 0);
  services_[0].streams = 0;
  services_[1].streams = 0;
  RunStreams(*channel);
  EXPECT_EQ(services_[0].streams + services_[1].streams, 8);
  EXPECT_GE(services_[0].streams.load(), 3);
  EXPECT_GE(services_[1].streams.load(), 3);
}

TEST_F(TwoServers, PickFirstKeepsEveryStreamOnOneServer) {
  ChannelOptions options;
  options.target = ListTarget();
  options.lb_policy = "pick_first";
  RunStreams(options);
  EXPECT_EQ(std::max(services_[0].streams.load(), services_[1].streams.load()), 8);
}

TEST(ChannelOptionsTest, PolicyDefaultsAndBadValues) {
  ChannelOptions o;
  o.target = "127.0.0.1:1";
  EXPECT_EQ(EffectiveLbPolicy(o), "pick_first");
  o.target = "dns:///tof-server.tof.svc:50051";
  EXPECT_EQ(EffectiveLbPolicy(o), "round_robin");
  o.lb_policy = "weighted";
  Status bad = MakeChannel(o).status();
  EXPECT_NE(bad.message().find("--lb"), std::string::npos) << bad.message();
  o.lb_policy = "";
  o.target = "ipv4:127.0.0.1:1,nonsense";
  EXPECT_FALSE(MakeChannel(o).ok());
}

}  // namespace
}  // namespace tof::client
