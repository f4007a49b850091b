// A private single-node Slurm for a test (tests/slurm/private_slurm.sh):
// started in its own scratch directory on free ports, SLURM_CONF set for
// this process and its children (chuted, sbatch), stopped and its
// daemons' logs shown on a failure when it goes.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tests/temp_dir.h"

namespace chute::test_support {

class SlurmCluster {
 public:
  SlurmCluster();  // throws std::runtime_error when it does not come up
  ~SlurmCluster();
  SlurmCluster(const SlurmCluster&) = delete;
  SlurmCluster& operator=(const SlurmCluster&) = delete;

  std::filesystem::path conf() const { return dir_.path() / "slurm.conf"; }
  // private_slurm.sh's fault commands: kill-ctld, start-ctld, kill-slurmd,
  // start-slurmd. Throws when one fails.
  void control(const std::string& command);
  // A Slurm client command with SLURM_CONF set; its stdout.
  std::string client(const std::vector<std::string>& argv);
  std::string logs() const;

 private:
  TempDir dir_;
};

}  // namespace chute::test_support
