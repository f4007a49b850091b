#include "tests/slurm/slurm_cluster.h"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "tests/chuted_harness.h"
#include "tests/subprocess.h"

namespace chute::test_support {

namespace {

std::string script() { return std::string(CHUTE_SOURCE_DIR) + "/tests/slurm/private_slurm.sh"; }

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

SlurmCluster::SlurmCluster() {
  // Two ports in a row (slurmctld, slurmd); a free one and the next are
  // free nearly always, and a clash fails the start, so try a few.
  std::string why;
  for (int attempt = 0; attempt < 3; ++attempt) {
    const int port = free_port();
    const auto r = run_process({"/bin/bash", script(), "start", dir_.path().string(), std::to_string(port)}, 60);
    if (r.exit_status == 0) {
      ::setenv("SLURM_CONF", conf().c_str(), 1);
      return;
    }
    why = r.err;
    run_process({"/bin/bash", script(), "stop", dir_.path().string()}, 60);
  }
  throw std::runtime_error("the private Slurm did not start: " + why);
}

SlurmCluster::~SlurmCluster() { run_process({"/bin/bash", script(), "stop", dir_.path().string()}, 60); }

void SlurmCluster::control(const std::string& command) {
  const auto r = run_process({"/bin/bash", script(), command, dir_.path().string()}, 60);
  if (r.exit_status != 0) throw std::runtime_error("private_slurm.sh " + command + ": " + r.err);
}

std::string SlurmCluster::client(const std::vector<std::string>& argv) {
  std::vector<std::string> full{"/usr/bin/env", "SLURM_CONF=" + conf().string()};
  full.insert(full.end(), argv.begin(), argv.end());
  return run_process(full, 60).out;
}

std::string SlurmCluster::logs() const {
  return "--- slurmctld.log (tail)\n" + slurp(dir_.path() / "slurmctld.log") + "\n--- slurmd.log\n" +
         slurp(dir_.path() / "slurmd.log");
}

}  // namespace chute::test_support
