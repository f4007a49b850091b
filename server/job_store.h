// Every job the daemon knows, in SQLite (WAL) at DATA_DIR/jobs.db: id,
// request_id (unique), owner, name, the filled spec as JSON, state, reason,
// priority, timestamps (submit, start, end, first fetch, files removed),
// whether a cancel was accepted while it ran, whether a worker holds it
// while it is still QUEUED (handed to Slurm, waiting in Slurm's queue), the latest live
// statistics, and the sweep it belongs to. Sweeps (base spec, grid) have
// their own table in the same database. A database of an earlier version
// gets the columns and tables it lacks when opened. The store is the truth about a
// job's state; state changes are compare-and-set so that a cancel and a
// worker cannot both win. Thread-safe.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "chute/v1/chute_service.pb.h"
#include "proto/chute/v1/job_state.h"  // is_terminal

struct sqlite3;

namespace chute::server {

std::int64_t now_unix_ms();

class JobStore {
 public:
  // Opens (creating) the database. Throws std::runtime_error.
  explicit JobStore(const std::string& path);
  ~JobStore();
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;

  struct Inserted {
    v1::Job job;
    bool created = false;
  };
  // A new QUEUED job, or the existing one with this request_id. Throws
  // QueueFullError, naming the limit, when `queue_limit` jobs are queued
  // already, or `max_queued_per_user` (0: no limit) of this owner's.
  Inserted insert(const std::string& request_id, const std::string& owner,
                  const std::string& name, const std::string& spec_json, int queue_limit,
                  int max_queued_per_user = 0, int priority = 0);

  // A job to create in a batch.
  struct NewJob {
    std::string request_id, owner, name, spec_json;
    int priority = 0;
  };
  // All of `jobs` in one transaction, all or none: each as insert() would
  // (an existing request_id returns its job); the queue limits count the
  // batch's own jobs. Throws as insert(), the message naming the job's
  // place in the batch; then nothing was stored.
  // `check_existing` sees each job found by its request_id (created =
  // false) inside the transaction; what it throws undoes the batch.
  std::vector<Inserted> insert_all(const std::vector<NewJob>& jobs, int queue_limit, int max_queued_per_user = 0,
                                   const std::function<void(std::size_t, const Inserted&)>& check_existing = {});

  struct InsertedSweep {
    v1::Sweep sweep;  // with its jobs and counts
    bool created = false;
  };
  // A sweep (`def`: owner, name, base_spec, axes or points; the id and
  // create time are made here) and its jobs, in one transaction; or the
  // existing sweep with this request_id. A job's empty request_id becomes
  // "SWEEP-ID/INDEX".
  InsertedSweep insert_sweep(const std::string& request_id, const v1::Sweep& def, const std::vector<NewJob>& jobs,
                             int queue_limit, int max_queued_per_user = 0);
  // With its jobs (without their specs) in point order and its counts.
  std::optional<v1::Sweep> get_sweep(const std::string& id);
  // Oldest first, without base_spec, jobs and points, with counts; ""
  // owner: all.
  std::vector<v1::Sweep> list_sweeps(const std::string& owner);

  // Without `with_spec` the spec is left empty.
  std::optional<v1::Job> get(const std::string& id, bool with_spec = true);
  std::string spec_json(const std::string& id);

  struct Page {
    std::vector<v1::Job> jobs;
    std::string next_token;
  };
  // Oldest first. Throws BadRequestError for a malformed token.
  Page list(const std::vector<v1::Job::State>& states, const std::string& owner,
            const std::string& page_token, int page_size, const std::string& sweep_id = "");

  // Sets the state if it is one of `from`; false otherwise. RUNNING sets the
  // start time, a terminal state the end time. `held` (for QUEUED only; any
  // other state clears it): a worker holds the queued job, which waits
  // elsewhere (in Slurm's queue), so that no other worker takes it. Only
  // JobLifecycle calls it (job_lifecycle.h: with the event, and only as its
  // table allows).
  bool transition(const std::string& id, std::initializer_list<v1::Job::State> from,
                  v1::Job::State to, const std::string& reason, bool held = false);

  // A SUCCEEDED job whose files are still there goes back to QUEUED under
  // `spec_json` (its spec with a longer sampling), unfetched again; false
  // if it is not such a job (compare-and-set, as transition). Only
  // JobLifecycle calls it, as it calls transition().
  bool extend(const std::string& id, const std::string& spec_json, const std::string& reason);

  // A free QUEUED job held (hold) or a held one freed (release), with the
  // reason; false when it was not. set_wait_reason: a held QUEUED job's
  // new reason; false when it is not held or the reason is the same.
  bool hold(const std::string& id, const std::string& reason);
  bool release(const std::string& id, const std::string& reason);
  bool set_wait_reason(const std::string& id, const std::string& reason);

  // Records, durably, that a cancel was accepted for the job, if it is
  // RUNNING or held (check and write in one statement); false otherwise. The
  // worker that ends the job, or the recovery after a crash, makes it
  // CANCELLED: an accepted cancel is never lost to a crash.
  bool request_cancel(const std::string& id);
  bool cancel_requested(const std::string& id);

  std::optional<std::string> oldest_queued();
  // The owner's next job not held by a worker: highest priority, oldest
  // among equals.
  std::optional<std::string> next_queued_of(const std::string& owner);
  // Jobs by owner in one state (owners without any left out), by owner name.
  std::map<std::string, int> count_by_owner(v1::Job::State state);
  std::map<v1::Job::State, int> count_by_state();
  std::vector<std::string> ids_in_state(v1::Job::State state);
  // By owner, for the scheduler's turns and limits: the jobs in chuted's
  // queue (QUEUED, not held), and those that hold a slot (RUNNING, or
  // QUEUED held by a worker: waiting in Slurm).
  std::map<std::string, int> count_in_queue_by_owner();
  std::map<std::string, int> count_in_slots_by_owner();
  // The QUEUED jobs a worker holds.
  std::vector<std::string> ids_held();
  int count_in_state(v1::Job::State state);
  void set_live(const std::string& id, const v1::LiveStats& live);

  // Records the first complete fetch of a job's results.
  void mark_fetched(const std::string& id);
  // Finished jobs whose files are still there and due for removal at
  // `now_ms`: fetched at least `after_fetch_ms` ago, or never fetched and
  // ended at least `unfetched_ms` ago.
  std::vector<std::string> due_for_removal(std::int64_t now_ms, std::int64_t after_fetch_ms,
                                           std::int64_t unfetched_ms);
  void mark_removed(const std::string& id);

 private:
  void exec(const char* sql);
  v1::Job row_to_job(void* stmt, bool with_spec);
  // insert() without the lock, inside the caller's transaction.
  Inserted insert_locked(const NewJob& job, int queue_limit, int max_queued_per_user, const std::string& sweep_id);
  v1::Sweep row_to_sweep(void* stmt, bool with_jobs);

  std::mutex mutex_;
  sqlite3* db_ = nullptr;
};

// "QUEUED", "RUNNING", ...
std::string state_name(v1::Job::State state);

}  // namespace chute::server
