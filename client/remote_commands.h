// The commands that talk to chuted, one file each. Each takes the arguments
// after its name and returns the exit status.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "chute/v1/job_spec.pb.h"

namespace chute::cli {

int submit_command(const std::vector<std::string>& args);
int sweep_command(const std::vector<std::string>& args);
int status_command(const std::vector<std::string>& args);
int ls_command(const std::vector<std::string>& args);
int cancel_command(const std::vector<std::string>& args);
int extend_command(const std::vector<std::string>& args);
int watch_command(const std::vector<std::string>& args);
int fetch_command(const std::vector<std::string>& args);

}  // namespace chute::cli
