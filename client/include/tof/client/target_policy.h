#pragma once
// Which servers the load generator may be pointed at. Load tests run against
// loopback by default; a remote host is accepted only when the operator opts
// in AND every address the host resolves to lies in a private or
// documentation/benchmark range, so a typo can never aim a load test at a
// public address.
//
// Accepted with allow_remote_test_host:
//   IPv4  10.0.0.0/8, 172.16.0.0/12, 192.168.0.0/16 (RFC 1918 private),
//         100.64.0.0/10 (RFC 6598 shared address space),
//         169.254.0.0/16 (link local), 198.18.0.0/15 (RFC 2544 benchmarking),
//         192.0.2.0/24, 198.51.100.0/24, 203.0.113.0/24 (RFC 5737 test nets)
//   IPv6  fc00::/7 (unique local), fe80::/10 (link local),
//         2001:db8::/32 (RFC 3849 documentation)
// Always accepted: 127.0.0.0/8, ::1, and "localhost".

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "tof/status.h"

namespace tof::client {

struct HostPort {
  std::string host;  // without brackets for IPv6 literals
  int port = 0;      // 1..65535
};

// Parses "host:port", "[v6]:port", optionally prefixed with "dns:///" or
// "ipv4:" / "ipv6:" (gRPC target spellings). Errors name what is missing.
StatusOr<HostPort> ParseHostPort(std::string_view target);

// Every address of a gRPC target: one for "host:port" and "dns:///host:port"
// (DNS may still yield several), the comma-separated list of
// "ipv4:a:p,b:p" and "ipv6:[a]:p,[b]:p". Errors name the address at fault.
StatusOr<std::vector<HostPort>> ParseTargetAddresses(std::string_view target);

// How many servers `target` names: the addresses of a list, or every
// address its host resolves to (numeric literals need no DNS). Errors: a
// malformed target, a host that does not resolve.
StatusOr<std::size_t> CountServerAddresses(std::string_view target);

enum class AddressClass { kLoopback, kPrivateOrTest, kPublic };

// Classifies an IPv4 address given in host byte order.
AddressClass ClassifyIpv4(std::uint32_t address);
// Classifies an IPv6 address (16 bytes, network order). IPv4-mapped
// addresses (::ffff:a.b.c.d) are classified as their IPv4 address.
AddressClass ClassifyIpv6(const std::uint8_t (&address)[16]);

// Resolves every host of `target` (numeric literals need no DNS) and checks
// every resulting address against the policy above. OK when allowed;
// INVALID_ARGUMENT when the target is malformed, FAILED_PRECONDITION naming
// the offending address when it is not allowed.
Status CheckLoadTestTarget(std::string_view target,
                           bool allow_remote_test_host);

}  // namespace tof::client
