#include "tof/client/target_policy.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>

#include <cstring>

namespace tof::client {
namespace {

std::uint32_t V4(const char* text) {
  in_addr a{};
  EXPECT_EQ(inet_pton(AF_INET, text, &a), 1) << text;
  return ntohl(a.s_addr);
}

AddressClass V6(const char* text) {
  in6_addr a{};
  EXPECT_EQ(inet_pton(AF_INET6, text, &a), 1) << text;
  std::uint8_t bytes[16];
  std::memcpy(bytes, a.s6_addr, 16);
  return ClassifyIpv6(bytes);
}

TEST(ParseHostPortTest, AcceptsTheUsualSpellings) {
  auto a = ParseHostPort("127.0.0.1:50051");
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->host, "127.0.0.1");
  EXPECT_EQ(a->port, 50051);
  auto b = ParseHostPort("[::1]:8080");
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->host, "::1");
  EXPECT_EQ(b->port, 8080);
  auto c = ParseHostPort("dns:///localhost:1");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->host, "localhost");
  auto d = ParseHostPort("ipv4:10.0.0.1:99");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->host, "10.0.0.1");
}

TEST(ParseHostPortTest, RejectsMalformedTargets) {
  for (const char* bad : {"",
                          "localhost",
                          "localhost:",
                          ":50051",
                          "host:0",
                          "host:65536",
                          "host:12ab",
                          "::1:80",
                          "[::1]",
                          "[::1:80"}) {
    EXPECT_FALSE(ParseHostPort(bad).ok()) << bad;
  }
}

TEST(ClassifyTest, Ipv4Ranges) {
  EXPECT_EQ(ClassifyIpv4(V4("127.0.0.1")), AddressClass::kLoopback);
  EXPECT_EQ(ClassifyIpv4(V4("127.255.1.2")), AddressClass::kLoopback);
  for (const char* a : {"10.1.2.3",
                        "172.16.0.1",
                        "172.31.255.255",
                        "192.168.1.1",
                        "100.64.0.1",
                        "198.18.5.5",
                        "192.0.2.10",
                        "198.51.100.7",
                        "203.0.113.200",
                        "169.254.1.1"}) {
    EXPECT_EQ(ClassifyIpv4(V4(a)), AddressClass::kPrivateOrTest) << a;
  }
  for (const char* a : {"8.8.8.8",
                        "172.32.0.1",
                        "172.15.255.255",
                        "192.169.0.1",
                        "1.1.1.1",
                        "100.128.0.1"}) {
    EXPECT_EQ(ClassifyIpv4(V4(a)), AddressClass::kPublic) << a;
  }
}

TEST(ClassifyTest, Ipv6Ranges) {
  EXPECT_EQ(V6("::1"), AddressClass::kLoopback);
  EXPECT_EQ(V6("::ffff:127.0.0.1"), AddressClass::kLoopback);
  EXPECT_EQ(V6("::ffff:10.0.0.1"), AddressClass::kPrivateOrTest);
  EXPECT_EQ(V6("fd12:3456::1"), AddressClass::kPrivateOrTest);
  EXPECT_EQ(V6("fe80::1"), AddressClass::kPrivateOrTest);
  EXPECT_EQ(V6("2001:db8::5"), AddressClass::kPrivateOrTest);
  EXPECT_EQ(V6("2001:4860:4860::8888"), AddressClass::kPublic);
  EXPECT_EQ(V6("::ffff:8.8.8.8"), AddressClass::kPublic);
}

TEST(CheckLoadTestTargetTest, LoopbackAlwaysAllowed) {
  EXPECT_TRUE(CheckLoadTestTarget("127.0.0.1:50051", false).ok());
  EXPECT_TRUE(CheckLoadTestTarget("[::1]:50051", false).ok());
  EXPECT_TRUE(CheckLoadTestTarget("localhost:50051", false).ok());
}

TEST(CheckLoadTestTargetTest, PrivateNeedsTheOptIn) {
  Status refused = CheckLoadTestTarget("10.20.30.40:50051", false);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("--allow-remote-test-host"),
            std::string::npos);
  EXPECT_TRUE(CheckLoadTestTarget("10.20.30.40:50051", true).ok());
  EXPECT_TRUE(CheckLoadTestTarget("[2001:db8::1]:50051", true).ok());
}

TEST(CheckLoadTestTargetTest, PublicIsNeverAllowed) {
  Status refused = CheckLoadTestTarget("8.8.8.8:443", true);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("public address 8.8.8.8"), std::string::npos)
      << refused.message();
  EXPECT_FALSE(CheckLoadTestTarget("[2001:4860::1]:443", true).ok());
  EXPECT_FALSE(CheckLoadTestTarget("no-port", true).ok());
}

TEST(ParseTargetAddressesTest, ListsAndSingleTargets) {
  StatusOr<std::vector<HostPort>> list =
      ParseTargetAddresses("ipv4:127.0.0.1:5001,127.0.0.2:5002");
  ASSERT_TRUE(list.ok()) << list.status().ToString();
  ASSERT_EQ(list->size(), 2u);
  EXPECT_EQ((*list)[1].host, "127.0.0.2");
  EXPECT_EQ((*list)[1].port, 5002);
  StatusOr<std::vector<HostPort>> v6 =
      ParseTargetAddresses("ipv6:[::1]:5001,[::1]:5002");
  ASSERT_TRUE(v6.ok());
  EXPECT_EQ(v6->size(), 2u);
  StatusOr<std::vector<HostPort>> dns =
      ParseTargetAddresses("dns:///tof-server:50051");
  ASSERT_TRUE(dns.ok());
  EXPECT_EQ(dns->front().host, "tof-server");
  Status bad = ParseTargetAddresses("ipv4:127.0.0.1:5001,127.0.0.1").status();
  EXPECT_NE(bad.message().find("127.0.0.1"), std::string::npos)
      << bad.message();
  EXPECT_FALSE(ParseTargetAddresses("ipv4:127.0.0.1:5001,").ok());
}

TEST(CountServerAddressesTest, ListsCountTheirDistinctAddresses) {
  EXPECT_EQ(*CountServerAddresses("127.0.0.1:5001"), 1u);
  EXPECT_EQ(*CountServerAddresses(
                "ipv4:127.0.0.1:5001,127.0.0.2:5001,127.0.0.1:5002"),
            3u);
  EXPECT_EQ(*CountServerAddresses("ipv4:127.0.0.1:5001,127.0.0.1:5001"), 1u);
  EXPECT_EQ(*CountServerAddresses("ipv6:[::1]:5001,[::1]:5002"), 2u);
  StatusOr<std::size_t> name = CountServerAddresses("dns:///localhost:5001");
  ASSERT_TRUE(name.ok()) << name.status().ToString();
  EXPECT_GE(*name, 1u);
  EXPECT_FALSE(CountServerAddresses("ipv4:127.0.0.1").ok());
  Status unknown =
      CountServerAddresses("dns:///no-such-host.invalid:1").status();
  EXPECT_NE(unknown.message().find("no-such-host.invalid"), std::string::npos)
      << unknown.message();
}

TEST(CheckLoadTestTargetTest, EveryAddressOfAListIsChecked) {
  EXPECT_TRUE(
      CheckLoadTestTarget("ipv4:127.0.0.1:5001,127.0.0.1:5002", false).ok());
  Status refused =
      CheckLoadTestTarget("ipv4:127.0.0.1:5001,8.8.8.8:5002", true);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("8.8.8.8"), std::string::npos);
}

}  // namespace
}  // namespace tof::client
