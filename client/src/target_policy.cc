#include "tof/client/target_policy.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <sys/socket.h>

#include <charconv>
#include <cstring>
#include <set>
#include <vector>

namespace tof::client {
namespace {

// True when the top `prefix_bits` bits of `address` equal those of `network`.
bool InIpv4Network(std::uint32_t address,
                   std::uint32_t network,
                   int prefix_bits) {
  const std::uint32_t mask =
      prefix_bits == 0 ? 0u : ~std::uint32_t{0} << (32 - prefix_bits);
  return (address & mask) == (network & mask);
}

constexpr std::uint32_t Ipv4(int a, int b, int c, int d) {
  return (static_cast<std::uint32_t>(a) << 24) |
         (static_cast<std::uint32_t>(b) << 16) |
         (static_cast<std::uint32_t>(c) << 8) | static_cast<std::uint32_t>(d);
}

std::string FormatAddress(const sockaddr* address) {
  char text[INET6_ADDRSTRLEN] = {};
  if (address->sa_family == AF_INET) {
    const auto* v4 = reinterpret_cast<const sockaddr_in*>(address);
    inet_ntop(AF_INET, &v4->sin_addr, text, sizeof(text));
  } else if (address->sa_family == AF_INET6) {
    const auto* v6 = reinterpret_cast<const sockaddr_in6*>(address);
    inet_ntop(AF_INET6, &v6->sin6_addr, text, sizeof(text));
  }
  return text;
}

}  // namespace

StatusOr<HostPort> ParseHostPort(std::string_view target) {
  for (std::string_view prefix : {"dns:///", "dns:", "ipv4:", "ipv6:"}) {
    if (target.starts_with(prefix)) {
      target.remove_prefix(prefix.size());
      break;
    }
  }
  if (target.empty()) return InvalidArgument("target is empty");
  HostPort out;
  std::string_view port_text;
  if (target.front() == '[') {
    const auto close = target.find(']');
    if (close == std::string_view::npos) {
      return InvalidArgument("target '" + std::string(target) +
                             "': '[' without a matching ']'");
    }
    out.host = std::string(target.substr(1, close - 1));
    if (close + 1 >= target.size() || target[close + 1] != ':') {
      return InvalidArgument("target '" + std::string(target) +
                             "' has no ':port' after the IPv6 address");
    }
    port_text = target.substr(close + 2);
  } else {
    const auto colon = target.rfind(':');
    if (colon == std::string_view::npos) {
      return InvalidArgument("target '" + std::string(target) +
                             "' has no ':port' (expected host:port)");
    }
    if (target.find(':') != colon) {
      return InvalidArgument("target '" + std::string(target) +
                             "': write IPv6 addresses as [address]:port");
    }
    out.host = std::string(target.substr(0, colon));
    port_text = target.substr(colon + 1);
  }
  if (out.host.empty()) {
    return InvalidArgument("target '" + std::string(target) + "' has no host");
  }
  int port = 0;
  const auto [end, error] = std::from_chars(
      port_text.data(), port_text.data() + port_text.size(), port);
  if (error != std::errc() || end != port_text.data() + port_text.size() ||
      port < 1 || port > 65535) {
    return InvalidArgument("target '" + std::string(target) + "': port '" +
                           std::string(port_text) +
                           "' is not a number in 1..65535");
  }
  out.port = port;
  return out;
}

AddressClass ClassifyIpv4(std::uint32_t a) {
  if (InIpv4Network(a, Ipv4(127, 0, 0, 0), 8)) return AddressClass::kLoopback;
  struct Range {
    std::uint32_t network;
    int prefix;
  };
  static constexpr Range kPrivateOrTest[] = {
      {Ipv4(10, 0, 0, 0), 8},
      {Ipv4(172, 16, 0, 0), 12},
      {Ipv4(192, 168, 0, 0), 16},
      {Ipv4(100, 64, 0, 0), 10},
      {Ipv4(169, 254, 0, 0), 16},
      {Ipv4(198, 18, 0, 0), 15},
      {Ipv4(192, 0, 2, 0), 24},
      {Ipv4(198, 51, 100, 0), 24},
      {Ipv4(203, 0, 113, 0), 24},
  };
  for (const Range& range : kPrivateOrTest) {
    if (InIpv4Network(a, range.network, range.prefix)) {
      return AddressClass::kPrivateOrTest;
    }
  }
  return AddressClass::kPublic;
}

AddressClass ClassifyIpv6(const std::uint8_t (&a)[16]) {
  static constexpr std::uint8_t kLoopback[16] = {
      0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};
  if (std::memcmp(a, kLoopback, 16) == 0) return AddressClass::kLoopback;
  static constexpr std::uint8_t kMappedPrefix[12] = {
      0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff};
  if (std::memcmp(a, kMappedPrefix, 12) == 0) {
    return ClassifyIpv4(Ipv4(a[12], a[13], a[14], a[15]));
  }
  if ((a[0] & 0xfe) == 0xfc) return AddressClass::kPrivateOrTest;  // fc00::/7
  if (a[0] == 0xfe && (a[1] & 0xc0) == 0x80) {
    return AddressClass::kPrivateOrTest;  // fe80::/10
  }
  if (a[0] == 0x20 && a[1] == 0x01 && a[2] == 0x0d && a[3] == 0xb8) {
    return AddressClass::kPrivateOrTest;  // 2001:db8::/32
  }
  return AddressClass::kPublic;
}

StatusOr<std::vector<HostPort>> ParseTargetAddresses(std::string_view target) {
  std::vector<HostPort> out;
  for (std::string_view scheme : {"ipv4:", "ipv6:"}) {
    if (!target.starts_with(scheme)) continue;
    std::string_view list = target.substr(scheme.size());
    for (;;) {
      const auto comma = list.find(',');
      StatusOr<HostPort> one = ParseHostPort(list.substr(0, comma));
      if (!one.ok()) return one.status();
      out.push_back(*one);
      if (comma == std::string_view::npos) return out;
      list.remove_prefix(comma + 1);
    }
  }
  StatusOr<HostPort> one = ParseHostPort(target);
  if (!one.ok()) return one.status();
  out.push_back(*one);
  return out;
}

namespace {

struct ResolvedAddress {
  std::string text;  // numeric, as FormatAddress writes it
  AddressClass cls;
};

// Every IPv4 and IPv6 address `host` resolves to (numeric literals need no
// DNS). Errors: a host that does not resolve.
StatusOr<std::vector<ResolvedAddress>> ResolveHost(const std::string& host) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* results = nullptr;
  const int rc = getaddrinfo(host.c_str(), nullptr, &hints, &results);
  if (rc != 0) {
    return FailedPrecondition("cannot resolve host '" + host +
                              "': " + gai_strerror(rc));
  }
  std::vector<ResolvedAddress> out;
  for (addrinfo* it = results; it != nullptr; it = it->ai_next) {
    if (it->ai_family == AF_INET) {
      const auto* v4 = reinterpret_cast<const sockaddr_in*>(it->ai_addr);
      out.push_back({FormatAddress(it->ai_addr),
                     ClassifyIpv4(ntohl(v4->sin_addr.s_addr))});
    } else if (it->ai_family == AF_INET6) {
      const auto* v6 = reinterpret_cast<const sockaddr_in6*>(it->ai_addr);
      std::uint8_t bytes[16];
      std::memcpy(bytes, v6->sin6_addr.s6_addr, 16);
      out.push_back({FormatAddress(it->ai_addr), ClassifyIpv6(bytes)});
    }
  }
  freeaddrinfo(results);
  return out;
}

Status CheckLoadTestHost(const std::string& host, bool allow_remote_test_host) {
  StatusOr<std::vector<ResolvedAddress>> addresses = ResolveHost(host);
  if (!addresses.ok()) return addresses.status();
  for (const ResolvedAddress& a : *addresses) {
    if (a.cls == AddressClass::kPublic) {
      return FailedPrecondition(
          "host '" + host + "' resolves to public address " + a.text +
          "; load tests run only against loopback or private/test ranges");
    }
    if (a.cls == AddressClass::kPrivateOrTest && !allow_remote_test_host) {
      return FailedPrecondition(
          "host '" + host + "' (" + a.text +
          ") is not loopback; pass --allow-remote-test-host to load a "
          "private/test-range host");
    }
  }
  if (addresses->empty()) {
    return FailedPrecondition("host '" + host + "' has no IP address");
  }
  return Status::Ok();
}

}  // namespace

StatusOr<std::size_t> CountServerAddresses(std::string_view target) {
  StatusOr<std::vector<HostPort>> hosts = ParseTargetAddresses(target);
  if (!hosts.ok()) return hosts.status();
  std::set<std::string> distinct;
  for (const HostPort& h : *hosts) {
    StatusOr<std::vector<ResolvedAddress>> addresses = ResolveHost(h.host);
    if (!addresses.ok()) return addresses.status();
    for (const ResolvedAddress& a : *addresses) {
      distinct.insert(a.text + ":" + std::to_string(h.port));
    }
  }
  return distinct.size();
}

Status CheckLoadTestTarget(std::string_view target,
                           bool allow_remote_test_host) {
  StatusOr<std::vector<HostPort>> addresses = ParseTargetAddresses(target);
  if (!addresses.ok()) return addresses.status();
  for (const HostPort& a : *addresses) {
    TOF_RETURN_IF_ERROR(CheckLoadTestHost(a.host, allow_remote_test_host));
  }
  return Status::Ok();
}

}  // namespace tof::client
