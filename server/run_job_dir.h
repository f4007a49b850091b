// chuted --run-job DIR: runs the job whose directory is DIR in this
// process, the code a local worker runs (run_job), with its events going
// to DIR/run-events.jsonl instead of the daemon's hub (event_file.h) and
// its end to DIR/run-outcome.txt. This is what a Slurm batch job execs on
// its node (slurm_executor.h); the data directory is on a file system
// shared with the daemon, at the same path.
//
// It first takes DIR's run lock (job_dir_lock.h): a second copy of the job
// exits at once, status 75, having touched nothing. SIGTERM (scancel, a
// time limit, a preemption) or SIGINT stops the run after its current
// step: it checkpoints and records "stopped".
// Exit status: 0 finished, 3 stopped, 1 failed, 75 another copy runs.
#pragma once

#include "server/options.h"

namespace chute::server {

inline constexpr int kRunJobBusyExit = 75;

int run_job_dir(const Options& options);

}  // namespace chute::server
