// Runs one job of the daemon through the core, the code path of `chute run`:
// resume_chute when the job's directory holds a checkpoint, run_chute
// otherwise; progress, Omega and histogram events go to the hub, the live
// statistics to the store, results.h5 to the job's directory.
#pragma once

#include <atomic>
#include <filesystem>
#include <string>

#include "chute/v1/chute_service.pb.h"
#include "server/event_hub.h"
#include "server/job_files.h"
#include "server/job_store.h"
#include "server/metrics.h"
#include "server/options.h"

namespace chute::server {

struct JobOutcome {
  bool stopped = false;  // `stop` was set and the run checkpointed (or failed to)
  bool failed = false;
  std::string reason;
};


// Never throws: a failure is an outcome (a bad spec, a simulation that
// blew up, a write error), which ends this job only. `stop` stops the run
// after the current step (a checkpoint is written first). With `metrics`,
// the job's stepping rate is reported there, labelled with `owner`.
JobOutcome run_job(const std::string& job_id, const std::filesystem::path& dir, const std::string& spec_json,
                   const Options& options, const std::atomic<bool>& stop, EventHub& hub, JobStore& store,
                   Metrics* metrics = nullptr, const std::string& owner = "");

}  // namespace chute::server
