// How `chute` reports an error: exactly one line on stderr, so that scripts
// and tests can rely on its shape.
#pragma once

#include <string_view>

namespace chute::cli {

// Prints "chute: error: <message>" on stderr, newlines in the message
// folded into spaces.
void print_error(std::string_view message);

}  // namespace chute::cli
