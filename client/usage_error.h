// A command line `chute` cannot use: a flag unknown, a value missing or out
// of range. main() prints it with the command's usage and exits 2.
#pragma once

#include <stdexcept>

namespace chute::cli {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace chute::cli
