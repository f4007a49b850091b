#include "common/loopback_address.h"

#include <arpa/inet.h>

#include <algorithm>
#include <cctype>

namespace chute {

namespace {

bool starts_with(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }

bool is_unix(std::string_view address) { return starts_with(address, "unix:") || starts_with(address, "unix-abstract:"); }

}  // namespace

std::string host_of(std::string_view a) {
  if (is_unix(a)) return "";
  for (std::string_view scheme : {"dns:///", "dns:", "ipv4:", "ipv6:"})
    if (starts_with(a, scheme)) {
      a.remove_prefix(scheme.size());
      break;
    }
  if (starts_with(a, "[")) {
    const auto close = a.find(']');
    return std::string(a.substr(1, close == std::string_view::npos ? std::string_view::npos : close - 1));
  }
  const auto colon = a.rfind(':');
  // More than one colon without brackets: a bare IPv6 address, no port.
  if (colon != std::string_view::npos && a.find(':') == colon) a = a.substr(0, colon);
  return std::string(a);
}

bool is_loopback_address(std::string_view address) {
  if (is_unix(address)) return true;
  std::string host = host_of(address);
  std::transform(host.begin(), host.end(), host.begin(), [](unsigned char c) { return std::tolower(c); });
  if (host == "localhost" || host == "localhost.") return true;
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  if (inet_pton(AF_INET6, host.c_str(), &v6) == 1) return IN6_IS_ADDR_LOOPBACK(&v6);
  return false;
}

}  // namespace chute
