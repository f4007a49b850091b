#include "client/error_line.h"

#include <cstdio>
#include <string>

#include "client/terminal_text.h"

namespace chute::cli {

void print_error(std::string_view message) {
  std::string line(message);
  for (char& c : line)
    if (c == '\n' || c == '\r') c = ' ';
  // The last guard for daemon text a caller did not escape itself (they
  // cut what they echo; this cuts the whole line, longer, as a backstop).
  line = printable(line, kMaxErrorLineBytes);
  std::fprintf(stderr, "chute: error: %s\n", line.c_str());
  std::fflush(stderr);
}

}  // namespace chute::cli
