#include "jobs/job_cost.h"

#include <algorithm>
#include <cmath>

namespace chute::job {

JobCost job_cost(const chute::RunConfig& config) {
  const double dt = config.effective_dt();
  // As core/chute_run.cc: llround(duration / dt), at least one sampling step.
  const auto equilibrate = static_cast<std::int64_t>(std::llround(config.equilibrate_time / dt));
  const auto sample = std::max<std::int64_t>(1, std::llround(config.sample_time / dt));
  JobCost c;
  c.flowing_particles = config.geometry.flowing_particles;
  c.steps = equilibrate + sample;
  c.particle_steps = static_cast<double>(c.flowing_particles) * static_cast<double>(c.steps);
  return c;
}

}  // namespace chute::job
