// The command line of `chute run`.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "client/usage_error.h"

namespace chute::cli {

struct RunOptions {
  std::string spec_path;
  std::string out_dir;
  std::optional<int> threads;  // overrides run.threads
  bool force = false;          // replace an earlier run's results in out_dir
  std::string resume_dir;      // continue the run saved in this results directory
  std::string extend_dir;      // sample the finished run in this directory for longer
  std::optional<double> extend_sample_tau;  // with extend_dir: tau of sampling to add
  double checkpoint_wall_minutes = 15.0;  // wall time between checkpoints; 0: none
  // A sweep run here: grid axes as --set gives them ("FIELD=V1,V2"), or a
  // CSV list of points; each point in out_dir/<job-name>/.
  std::vector<std::string> sets;
  std::string points_path;
  bool help = false;
};

// Parses the arguments after "run". Throws UsageError.
RunOptions parse_run_options(const std::vector<std::string>& args);

extern const char* const kRunUsage;

}  // namespace chute::cli
