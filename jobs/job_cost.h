// What a job costs to run, for the daemon's admin limit
// (--max-job-particle-steps): flowing spheres x the steps it will take at
// most.
#pragma once

#include <cstdint>

#include "core/chute_run.h"

namespace chute::job {

struct JobCost {
  std::int64_t flowing_particles = 0;
  // Equilibration (its cap, with run.equilibrate_until_steady) plus
  // sampling, at the step the run will use.
  std::int64_t steps = 0;
  double particle_steps = 0.0;  // a double: the product may exceed int64
};

// From a validated config (to_run_config), counting steps as the run loop
// does.
JobCost job_cost(const chute::RunConfig& config);

}  // namespace chute::job
