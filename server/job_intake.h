// What a submitted job must pass before the daemon takes it, and taking it:
// the policy behind SubmitJob (and behind any RPC that submits several jobs
// at once). prepare() checks one request against everything (request
// fields, the spec, the admin's limits, the caller's right to the owner,
// free disk) and creates nothing, so a batch can prepare every request
// before it creates any; create() stores a prepared job, writes its
// directory and queues it.
//
// The queue limits (--queue-limit, --max-queued-per-user) are not checked
// here: JobStore::insert checks and inserts in one transaction, so that two
// submits at once cannot both take the last place. A batch that must be
// all or none needs the store to insert all its jobs in one transaction.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "chute/v1/chute_service.pb.h"
#include "core/chute_run.h"
#include "server/authenticator.h"
#include "server/event_hub.h"
#include "server/job_store.h"
#include "server/options.h"
#include "server/scheduler.h"

namespace chute::server {

// An uploaded initial state (SubmitJobRequest.initial_state) that passed
// its checks, written aside in JOBS_DIR/.incoming/ until create() links it
// into the job's directory; removed when the last PreparedJob holding it
// goes (so one upload may serve several jobs, as a sweep's points).
struct StagedUpload {
  std::filesystem::path path;
  std::string sha256_hex;  // lower-case
  std::string name;        // DataFile.name, for messages
  ~StagedUpload();
};

// A request that passed every check, ready for create().
struct PreparedJob {
  std::string request_id;
  std::string owner;  // as the caller may submit for (never taken on trust)
  int priority = 0;
  // Filled: every default written in, `derived` set; an uploaded initial
  // state named job::kInitialStateFile (relative to the job's directory).
  v1::JobSpec spec;
  std::string spec_json;  // spec as stored (spec.json)
  // What the spec converts to, converted once here and handed to the
  // scheduler (its cost) and the worker (the run) with the job.
  RunConfig config;
  std::shared_ptr<const StagedUpload> initial_state;  // with an upload only
};

class JobIntake {
 public:
  // Removes what a crash left in JOBS_DIR/.incoming/.
  JobIntake(const Options& options, const Authenticator& auth, std::filesystem::path jobs_dir, JobStore& store,
            EventHub& hub, Scheduler& scheduler);

  // From now on prepare() throws DrainingError.
  void set_draining() { draining_ = true; }

  // Validates the request and creates nothing. Throws the service errors
  // (service_errors.h) and the spec's (spec_error.h, ValidationError), each
  // naming the field or the flag: DrainingError; BadRequestError for a
  // missing request_id or spec, or an over-long field; LimitError for a
  // spec over --max-spec-bytes, a job over --max-job-particle-steps, a disk
  // under --min-free-disk-mb; PermissionError for an owner the caller may
  // not submit for, BadRequestError for one the token file does not know
  // (an admin's typo); for spec.geometry.initial_state_lammps_data,
  // BadRequestError without request.initial_state or with a wrong
  // sha256_hex, LimitError over --max-upload-mb; LimitError for a job whose
  // estimated memory is over --max-job-memory-mb.
  // `shared_upload`: the upload staged for an earlier job of the same
  // request (a sweep's points share one), used when request has none.
  PreparedJob prepare(const Caller& caller, const v1::SubmitJobRequest& request,
                      const std::shared_ptr<const StagedUpload>& shared_upload = nullptr) const;
  // Checks an upload (size, SHA-256) and writes it to .incoming/; throws
  // as prepare() does for it.
  std::shared_ptr<const StagedUpload> stage_upload(const v1::DataFile& file) const;

  // Stores the prepared job and queues it, or, for a request_id already
  // used, returns that job (created = false) if it is the same request.
  // Throws QueueFullError (the store's limits), ConflictError for a
  // request_id used for another job (another spec, file or owner; another
  // user's request_id too, without saying whose).
  v1::SubmitJobResponse create(const Caller& caller, const PreparedJob& job);

  // SubmitJobs: every request prepared, then all created or none, in one
  // transaction. Throws as prepare() and create() do, nested in ErrorAt
  // naming the job ("jobs[3]"), or BadRequestError for an empty batch or
  // one over job::kMaxSweepPoints.
  std::vector<v1::SubmitJobResponse> submit_all(const Caller& caller, const v1::SubmitJobsRequest& request);

  // CreateSweep: the grid (bounded before it is expanded) expanded into
  // its points, each prepared as a SubmitJob of it would be, then the
  // sweep and its jobs created in one transaction; a request_id already
  // used returns that sweep if it is the caller's and the same size.
  // Throws BadRequestError for a missing or over-long field, the grid's
  // errors (SweepGridError, SweepPointError), a point's as prepare() in
  // ErrorAt naming the point, and as create().
  v1::Sweep submit_sweep(const Caller& caller, const v1::CreateSweepRequest& request);

  // prepare, then create: SubmitJob.
  v1::SubmitJobResponse submit(const Caller& caller, const v1::SubmitJobRequest& request) {
    return create(caller, prepare(caller, request));
  }

 private:
  void check_free_disk() const;
  // Several prepared jobs, all or none, in one transaction: each as
  // create() would. Throws as create(), naming the job ("jobs[3]: ...");
  // then none was created.
  std::vector<v1::SubmitJobResponse> create_all(const Caller& caller, const std::vector<PreparedJob>& jobs);
  // A sweep (`def`: owner, name, base_spec, axes or points) and its
  // prepared jobs, one per point in point order, in one transaction.
  v1::Sweep create_sweep(const Caller& caller, const std::string& request_id, const v1::Sweep& def,
                         const std::vector<PreparedJob>& jobs);
  // A retried request_id must be the caller's and the same job (spec,
  // owner, upload); a QUEUED one whose upload a crash kept from its
  // directory gets it now. Throws ConflictError with `where` in front of
  // the message ("jobs[3]: ").
  void check_retry(const Caller& caller, const JobStore::Inserted& inserted, const PreparedJob& job,
                   const std::string& where = "") const;
  // A job just stored: its directory, upload, spec file and first event.
  void announce(const v1::Job& job, const PreparedJob& prepared);
  // Puts a prepared job's upload in its directory (a hard link, or a copy).
  void place_upload(const PreparedJob& job, const std::string& id) const;

  const Options& options_;
  const Authenticator& auth_;
  std::filesystem::path jobs_dir_;
  JobStore& store_;
  EventHub& hub_;
  Scheduler& scheduler_;
  std::atomic<bool> draining_{false};
};

}  // namespace chute::server
