// `chute run SPEC.json --out DIR`: one job, in this process, start to end.
#pragma once

#include <string>
#include <vector>

namespace chute::cli {

// Runs the command on the arguments after "run" and returns the exit
// status (exit_status.h).
int run_command(const std::vector<std::string>& args);

}  // namespace chute::cli
