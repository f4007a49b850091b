// Whether a gRPC address stays on this machine: the rule by which chuted
// refuses to take tokens over plain TCP from the network, and `chute`
// refuses to send one there. Loopback is 127.0.0.0/8, ::1, `localhost`, and
// unix: sockets.
#pragma once

#include <string>
#include <string_view>

namespace chute {

// The host of "HOST:PORT", "[V6]:PORT", "dns:///HOST:PORT", "ipv4:HOST:PORT"
// (without brackets); "" for a unix: address.
std::string host_of(std::string_view address);

bool is_loopback_address(std::string_view address);

}  // namespace chute
