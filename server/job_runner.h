// Runs one job of the daemon in its directory, as `chute run` does
// (jobs/run_in_dir.h: resumed from a checkpoint, extended from a final
// state, or fresh); progress, Omega and histogram events go to the hub, the
// live statistics to the store.
#pragma once

#include <atomic>
#include <filesystem>
#include <string>

#include "chute/v1/chute_service.pb.h"
#include "core/chute_run.h"
#include "server/event_hub.h"
#include "jobs/job_dir.h"
#include "server/job_store.h"
#include "server/metrics.h"
#include "server/options.h"

namespace chute::server {

struct JobOutcome {
  bool stopped = false;  // `stop` was set and the run checkpointed (or failed to)
  bool failed = false;
  // Executors that run jobs elsewhere (slurm_executor.h): the job was
  // cancelled there, not through the daemon (scancel); or it runs on
  // while the daemon stops, to be re-adopted at the next start.
  bool cancelled = false;
  bool detached = false;
  std::string reason;
};


// Where a run's events and live statistics go: the daemon's hub and store
// for a local worker, the job directory's event file for a run on another
// machine (chuted --run-job, see run_job_dir.h).
class JobSink {
 public:
  virtual ~JobSink() = default;
  virtual void append(v1::JobEvent event) = 0;
  virtual void set_live(const v1::LiveStats& live) = 0;
};

// Never throws: a failure is an outcome (a bad spec, a simulation that
// blew up, a write error), which ends this job only. `stop` stops the run
// after the current step (a checkpoint is written first). With `metrics`,
// the job's stepping rate is reported there, labelled with `owner`.
// `config`: what spec_json converts to, when the caller has it (converted
// at submit); without it spec_json is converted here, once.
JobOutcome run_job(const std::string& job_id, const std::filesystem::path& dir, const std::string& spec_json,
                   const Options& options, const std::atomic<bool>& stop, EventHub& hub, JobStore& store,
                   Metrics* metrics = nullptr, const std::string& owner = "", const RunConfig* config = nullptr);
// The same run with its events and live statistics going to `sink`.
JobOutcome run_job(const std::string& job_id, const std::filesystem::path& dir, const std::string& spec_json,
                   const Options& options, const std::atomic<bool>& stop, JobSink& sink,
                   Metrics* metrics = nullptr, const std::string& owner = "", const RunConfig* config = nullptr);

}  // namespace chute::server
