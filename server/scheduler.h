// The worker threads: each takes the next QUEUED job (owners take turns,
// fair_share.h; within an owner's queue the highest priority, then the
// oldest), sets it RUNNING (compare-and-set), hands it to the executor
// (executor.h: run_job on this thread, or a Slurm job) and records the
// outcome. A Slurm job is not running while it waits in Slurm's queue: the
// worker holds it QUEUED (JobStore's held, out of the queue, counted as its
// owner's running one) and it becomes RUNNING when the executor says its
// run began. Every state change goes through the scheduler's JobLifecycle
// (job_lifecycle.h), which the intake and the service use too. An owner running --max-running-per-user
// jobs waits for one of them to end; every queued job waits while the disk
// has less than --min-free-disk-mb free.
// Cancelling a queued job ends it at once; cancelling a running one records
// the cancel in the store (so that a crash cannot lose it: recover() ends
// such a job CANCELLED) and then sets its stop flag. drain() stops taking jobs and stops the running ones, which
// checkpoint and go back to QUEUED to continue at the next start.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/event_hub.h"
#include "server/executor.h"
#include "jobs/job_cost.h"
#include "server/job_lifecycle.h"
#include "server/job_store.h"
#include "server/metrics.h"
#include "server/options.h"
#include "server/queue_forecast.h"

namespace chute::server {

class Scheduler {
 public:
  // Without an executor, jobs run on --workers local threads.
  Scheduler(const Options& options, std::filesystem::path jobs_dir, JobStore& store, EventHub& hub,
            Metrics* metrics = nullptr, std::unique_ptr<Executor> executor = nullptr);
  ~Scheduler();  // drains

  // Puts jobs left RUNNING by a crash back in the queue (or ends them
  // CANCELLED when a cancel had been accepted for them), and gives every
  // other unfinished job the state event a crash kept from its events
  // (JobLifecycle::reconcile: the QUEUED of a job whose submit the crash
  // cut short, say). With an
  // executor that runs jobs elsewhere (Slurm) a RUNNING job stays RUNNING
  // and is re-adopted by the first free worker, as is a QUEUED one held
  // (waiting in Slurm). Call before start.
  void recover();
  void start();
  void wake();  // a job was queued
  // Throws NotFoundError. Returns the job as it is after the request (a
  // running job is still RUNNING until its worker has stopped it, but the
  // cancel is in the store by then).
  v1::Job cancel(const std::string& id);
  // Cancels each of `jobs` (as last read) that had not finished, the
  // queued first, so that a worker a cancelled one frees does not start
  // one of them meanwhile; returns how many.
  int cancel_unfinished(const std::vector<v1::Job>& jobs);
  // ExtendJob: a SUCCEEDED job samples `more_sample_tau` more from its exact
  // final state. Its spec (in the store, spec.json, the results) records the
  // longer sampling; it goes back to QUEUED, its events numbered on, and a
  // worker continues it (run_job). Throws PreconditionError unless it is
  // SUCCEEDED with its final state on disk, BadRequestError naming
  // sample_tau unless more_sample_tau is finite and > 0.
  v1::Job extend(const std::string& id, double more_sample_tau);
  // Returns once every worker has stopped.
  void drain();

  // A job just queued (or extended) and the config its spec converts to,
  // so that neither forecast() nor the worker converts the spec again. A
  // job queued before this daemon started has none: its worker converts
  // spec.json once (job::stored_job).
  void queued(const std::string& id, RunConfig config);

  // The one owner of job state changes.
  JobLifecycle& lifecycle() { return lifecycle_; }

  // Each queued job's place in the order the workers will take them and
  // the seconds until it starts (queue_forecast.h), keyed by job id.
  std::map<std::string, QueuePlace> forecast();

 private:
  // A cancelled job never resumes: its checkpoint goes.
  void drop_checkpoint(const std::string& id) const;
  // Whether the job was cancelled is the store's cancel_requested, not
  // kept here.
  struct Running {
    std::atomic<bool> stop{false};
  };
  void work();
  // Under mutex_: the next job to run, set RUNNING; nullopt when none may.
  struct Taken {
    std::string id, owner;
    std::int64_t create_ms = 0;
    bool first_start = false;
    bool adopting = false;
    bool running = false;  // RUNNING in the store (else QUEUED, held)
  };
  std::optional<Taken> take_next();
  // Under mutex_: DATA_DIR's disk has less than --min-free-disk-mb free.
  bool disk_low();

  const Options& options_;
  std::filesystem::path jobs_dir_;
  JobStore& store_;
  EventHub& hub_;
  Metrics* metrics_;
  JobLifecycle lifecycle_;
  std::unique_ptr<Executor> executor_;
  std::mutex mutex_;
  std::deque<std::string> adopt_;  // RUNNING jobs of an earlier daemon, to take over
  std::string last_served_;  // owner of the job started last
  bool disk_low_ = false;    // as last found, to log changes only
  std::condition_variable wake_;
  bool draining_ = false;
  std::map<std::string, std::shared_ptr<Running>> running_;
  std::vector<std::thread> workers_;
  // forecast()'s: each queued or running job's cost (parsed from its spec
  // once), and the particle-steps per wall second of one job last measured
  // from the running jobs' progress (0: not yet).
  std::mutex forecast_mutex_;
  std::map<std::string, job::JobCost> costs_;
  std::map<std::string, RunConfig> configs_;  // queued(), until a worker takes it
  std::atomic<double> rate_{0};
  job::JobCost cost_of(const std::string& id);
  std::optional<RunConfig> take_config(const std::string& id);
};

}  // namespace chute::server
