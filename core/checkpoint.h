// checkpoint.h5: the whole state of a chute run between two steps, so that
// a stopped or crashed run continues bit for bit as if never interrupted:
// particles with their forces, open contacts with springs and birth steps,
// the step, the phase, the time series, the steady-state windows and every
// observer accumulator. Written to a temporary name, fsynced and renamed.
// Numbers are stored as float64 (integers below 2^53 are exact).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "core/box.h"
#include "core/chute_observers.h"
#include "core/run_results.h"
#include "core/simulation.h"
#include "core/steady_state.h"

namespace chute {

struct RunCheckpoint {
  std::string spec_json;  // the job as run; a resume must match it
  Box box;
  Simulation::State sim;
  std::int64_t base_particles = 0;
  std::int64_t sample_begin = -1;  // -1: still equilibrating
  TimeSeries timeseries;
  SteadyStateDetector::State steady;
  ChuteObservers::State observers;
};

// A checkpoint that cannot be resumed: unreadable, or another run's (its
// spec or its pile differ). Its own type, so that a front end that may
// start a job over (the daemon) does so for this and for nothing else: a
// run that fails once resumed (out of memory, a full disk) keeps its
// checkpoint.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws std::runtime_error naming the file and the cause.
void write_checkpoint(const std::string& path, const RunCheckpoint& checkpoint);
// Throws CheckpointError naming the file and the cause (std::bad_alloc as
// it is).
RunCheckpoint read_checkpoint(const std::string& path);

}  // namespace chute
