#include "client/error_line.h"

#include <cstdio>
#include <string>

namespace chute::cli {

void print_error(std::string_view message) {
  std::string line(message);
  for (char& c : line)
    if (c == '\n' || c == '\r') c = ' ';
  std::fprintf(stderr, "chute: error: %s\n", line.c_str());
  std::fflush(stderr);
}

}  // namespace chute::cli
