// Where the scheduler's jobs run. The scheduler owns the queue, the turns
// between owners, the limits and every state change in the store; an
// executor only runs one job it was handed, to its end, and says how it
// ended. LocalExecutor runs it on a thread of this daemon (the default);
// SlurmExecutor (slurm_executor.h) as a Slurm batch job on a cluster.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "server/event_hub.h"
#include "server/job_runner.h"
#include "server/job_store.h"
#include "server/metrics.h"
#include "server/options.h"

namespace chute::server {

struct ExecutorJob {
  std::string id, owner;
  std::filesystem::path dir;
  std::string spec_json;
  // Left RUNNING by an earlier daemon: it may be running still (Slurm) and
  // is taken over, not started again.
  bool adopting = false;
  // RUNNING in the store as it is handed over (an adopted job whose run
  // had begun); else QUEUED.
  bool running = false;
  // What an executor whose jobs wait elsewhere before they run
  // (starts_when_taken() false) says of the job, each time it changes: it
  // waits there and why (the job is QUEUED with that reason), or its run
  // has begun (RUNNING), always before it returns the outcome of a run that
  // began. A job it ends while QUEUED never ran.
  std::function<void(const std::string& reason)> waiting, started;
  // What spec_json converts to, when this daemon converted it at submit
  // (Scheduler::queued); else the executor converts spec_json.
  std::optional<RunConfig> config;
};

class Executor {
 public:
  virtual ~Executor() = default;
  // Jobs run at once (the scheduler's worker threads).
  virtual int slots() const = 0;
  // Whether a job the daemon left RUNNING is re-adopted at the next start
  // (it ran on, elsewhere) rather than requeued.
  virtual bool adopts_running() const = 0;
  // Whether a job runs as soon as a worker takes it (local threads): it is
  // RUNNING from then on. Otherwise (Slurm) the job stays QUEUED, held by
  // the worker, until the executor reports it started.
  virtual bool starts_when_taken() const { return true; }
  // Runs the job to its end. `stop` is set for a cancel (the store has
  // cancel_requested) or for the daemon's drain. Never throws.
  virtual JobOutcome run(const ExecutorJob& job, const std::atomic<bool>& stop) = 0;
};

class LocalExecutor : public Executor {
 public:
  LocalExecutor(const Options& options, EventHub& hub, JobStore& store, Metrics* metrics)
      : options_(options), hub_(hub), store_(store), metrics_(metrics) {}
  int slots() const override { return options_.workers; }
  bool adopts_running() const override { return false; }
  JobOutcome run(const ExecutorJob& job, const std::atomic<bool>& stop) override {
    return run_job(job.id, job.dir, job.spec_json, options_, stop, hub_, store_, metrics_, job.owner,
                   job.config ? &*job.config : nullptr);
  }

 private:
  const Options& options_;
  EventHub& hub_;
  JobStore& store_;
  Metrics* metrics_;
};

}  // namespace chute::server
