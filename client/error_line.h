// How `chute` reports an error: exactly one line on stderr, so that scripts
// and tests can rely on its shape.
#pragma once

#include <cstddef>
#include <string_view>

namespace chute::cli {

inline constexpr std::size_t kMaxErrorLineBytes = 4000;

// Prints "chute: error: <message>" on stderr, newlines in the message
// folded into spaces, other control characters escaped (printable()), and
// the whole cut at kMaxErrorLineBytes.
void print_error(std::string_view message);

}  // namespace chute::cli
