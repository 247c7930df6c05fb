// Client-side load balancing (channel.h): a multi-address target spreads
// streams over every server round robin, each stream staying on one, once
// WaitForServers (health.h) has seen every server answer; pick_first keeps
// them all on one.

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "client/fake_reconstruction.h"
#include "tof/client/async_stream_runner.h"
#include "tof/client/channel.h"
#include "tof/client/health.h"

namespace tof::client {
namespace {

class TwoServers : public ::testing::Test {
 protected:
  void SetUp() override {
    grpc::EnableDefaultHealthCheckService(true);  // WaitForServers asks it
    for (int i = 0; i < 2; ++i) {
      grpc::ServerBuilder builder;
      builder.AddListeningPort(
          "127.0.0.1:0", grpc::InsecureServerCredentials(), &ports_[i]);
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
  std::vector<StreamRunReport> RunStreams(
      const std::shared_ptr<grpc::Channel>& channel) {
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
    return reports;
  }
  std::string Peer(int i) const {
    return "ipv4:127.0.0.1:" + std::to_string(ports_[i]);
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
  // The first round on a new channel: without the wait, streams opened
  // before the second connection is up would all go to the first server.
  const std::vector<std::string> up = WaitForServers(*channel, 2, 10.0);
  ASSERT_EQ(up.size(), 2u);
  EXPECT_NE(up[0], up[1]);
  const std::vector<StreamRunReport> reports = RunStreams(*channel);
  EXPECT_EQ(services_[0].streams + services_[1].streams, 8);
  EXPECT_GE(services_[0].streams.load(), 3);
  EXPECT_GE(services_[1].streams.load(), 3);
  // Each report names the server that answered it.
  int on_first = 0;
  for (const StreamRunReport& r : reports) {
    ASSERT_EQ(r.servers.size(), 1u);
    EXPECT_TRUE(r.servers[0] == Peer(0) || r.servers[0] == Peer(1))
        << r.servers[0];
    on_first += r.servers[0] == Peer(0);
  }
  EXPECT_EQ(on_first, services_[0].streams.load());
}

TEST_F(TwoServers, WaitForServersReturnsThoseUpWhenOneNeverAnswers) {
  ChannelOptions options;
  options.target = ListTarget() + ",127.0.0.1:1";  // nothing listens on port 1
  StatusOr<std::shared_ptr<grpc::Channel>> channel = MakeChannel(options);
  ASSERT_TRUE(channel.ok()) << channel.status().ToString();
  const auto start = std::chrono::steady_clock::now();
  const std::vector<std::string> up = WaitForServers(*channel, 3, 1.0);
  const double waited_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  EXPECT_EQ(up.size(), 2u);
  EXPECT_GE(waited_s, 0.9);  // it waited for the third until the timeout
}

TEST_F(TwoServers, PickFirstKeepsEveryStreamOnOneServer) {
  ChannelOptions options;
  options.target = ListTarget();
  options.lb_policy = "pick_first";
  RunStreams(options);
  EXPECT_EQ(std::max(services_[0].streams.load(), services_[1].streams.load()),
            8);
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
