// --executor slurm: each job is one Slurm batch job that execs
// `chuted --run-job DIR` on its node (run_job_dir.h: the local worker's
// code), DIR being the job's directory on a file system shared by the
// daemon and the nodes at the same path. chuted follows the run's event
// file (event_file.h) and republishes its events, so watchers see what a
// local worker would send; the run's outcome file and Slurm's view of the
// job (one poll for all jobs, slurm_commands.h) tell whether it waits in
// Slurm's queue (the job stays QUEUED with Slurm's reason), runs (RUNNING:
// Slurm says so, or the run's events arrive) or how it ended:
//   finished / failed            -> SUCCEEDED / FAILED
//   cancelled by chuted (scancel) -> CANCELLED (it checkpointed first)
//   scancel from outside chuted  -> CANCELLED
//   anything else (time limit, node lost, preempted and not requeued,
//   out of memory, lost in a controller crash) -> submitted again, resuming
//   from its checkpoint, up to kMaxSubmits times.
// A job Slurm requeues itself (--requeue) stays the same Slurm job. The
// Slurm job id is kept in DIR/slurm-job, and the job is named
// chute-<chuted id>: a restarted daemon re-adopts its jobs by that id,
// checked against the name (a controller crash can reuse ids), or by the
// name when the daemon died between sbatch and storing the id; it never
// submits a job twice. While the daemon drains the jobs run on.
#pragma once

#include "jobs/job_dir.h"
#include "server/executor.h"
#include "server/slurm_commands.h"

namespace chute::server {

inline constexpr int kMaxSubmits = 5;

class SlurmExecutor : public Executor {
 public:
  // Throws std::runtime_error (naming the flag) when Slurm cannot be used.
  SlurmExecutor(const Options& options, EventHub& hub, JobStore& store);
  ~SlurmExecutor() override;
  int slots() const override { return options_.slurm_max_jobs; }
  bool adopts_running() const override { return true; }
  bool starts_when_taken() const override { return false; }
  JobOutcome run(const ExecutorJob& job, const std::atomic<bool>& stop) override;

 private:
  JobOutcome follow(const ExecutorJob& job, const std::atomic<bool>& stop);
  std::vector<std::string> sbatch_args(const ExecutorJob& job, int time_factor) const;

  const Options& options_;
  EventHub& hub_;
  JobStore& store_;
  std::string chuted_path_;
  SlurmPoller poller_;
};

}  // namespace chute::server
