// What a job's run will need of memory at its peak, estimated from its
// config before it is accepted, for the daemon's admission limit
// (--max-job-memory-mb).
#pragma once

#include <cstdint>

#include "core/chute_run.h"

namespace chute::job {

struct JobMemory {
  std::int64_t spheres = 0;  // flowing and (estimated) base spheres
  std::int64_t slabs = 0;    // depth slabs the observers will hold
  double bytes = 0.0;        // estimated peak, the whole run
};

// From a validated config (to_run_config). The formula and where its
// constants come from are in job_memory.cc.
JobMemory job_memory(const chute::RunConfig& config);

}  // namespace chute::job
