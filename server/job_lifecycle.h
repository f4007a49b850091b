// The job state machine, with its one owner. A transition is three things
// that must go together: the store's state (compare-and-set, the truth
// that GetJob, the queue and recovery read), the job's state event (what
// watchers follow, in events.jsonl) and the count in
// chuted_job_transitions_total. JobLifecycle does all three; nothing else
// writes a job's state or its state events.
//
// The store and the events are two files (SQLite, and one JSON-lines file
// per job), so a crash can fall between the two writes. The order is fixed
// (the store first, so that a watcher who has seen an event finds the job
// in that state), and one rule repairs the gap: reconcile() logs the
// store's state when the job's last state event differs from it. Recovery
// runs it for every unfinished job before the workers start; a watcher
// or fetch of a finished job whose terminal event is missing runs it after
// a grace period (await_terminal_event), since that event may be only
// moments late.
#pragma once

#include <chrono>
#include <optional>
#include <string>

#include "chute/v1/chute_service.pb.h"
#include "proto/chute/v1/job_state.h"
#include "server/event_hub.h"
#include "server/job_store.h"
#include "server/metrics.h"

namespace chute::server {

struct JobTransition {
  v1::Job::State from, to;
  const char* when;
};

// Every transition a job may make; any other is refused. STATE_UNSPECIFIED
// is "not stored yet".
inline constexpr JobTransition kJobTransitions[] = {
    {v1::Job::STATE_UNSPECIFIED, v1::Job::QUEUED, "submitted (JobStore::insert, insert_all, insert_sweep)"},
    {v1::Job::QUEUED, v1::Job::RUNNING, "a local worker takes it, or its run starts on a Slurm node"},
    {v1::Job::QUEUED, v1::Job::CANCELLED, "cancelled while queued (in chuted's queue or Slurm's)"},
    {v1::Job::QUEUED, v1::Job::FAILED, "Slurm refused it, or stayed unreachable, before its run began"},
    {v1::Job::RUNNING, v1::Job::SUCCEEDED, "the run finished"},
    {v1::Job::RUNNING, v1::Job::FAILED, "the run failed"},
    {v1::Job::RUNNING, v1::Job::CANCELLED,
     "a cancel accepted while it ran (also across a restart), or Slurm's scancel from outside"},
    {v1::Job::RUNNING, v1::Job::QUEUED,
     "a drain stopped it, the daemon restarted while it ran, or it waits in Slurm's queue again (resubmitted "
     "or requeued by Slurm)"},
    {v1::Job::SUCCEEDED, v1::Job::QUEUED, "ExtendJob: it samples on"},
};

bool transition_allowed(v1::Job::State from, v1::Job::State to);

// A transition the table does not hold.
class IllegalTransitionError : public std::logic_error {
  using std::logic_error::logic_error;
};

class JobLifecycle {
 public:
  // Without `metrics` nothing is counted.
  JobLifecycle(JobStore& store, EventHub& hub, Metrics* metrics = nullptr);

  // A job the store has just inserted (QUEUED): its QUEUED event, after
  // which a worker may claim it (Scheduler::take_next waits for it).
  void submitted(const std::string& id);

  // `from` -> `to` in the store, then the event with `reason`, then the
  // count. False, and nothing written, when the job is not in `from` (a
  // cancel and a worker raced; the other won). Throws
  // IllegalTransitionError for a pair kJobTransitions does not hold.
  // `held`: to QUEUED with a worker holding the job (JobStore::transition).
  bool transition(const std::string& id, v1::Job::State from, v1::Job::State to, const std::string& reason,
                  bool held = false);

  // A QUEUED job that a worker hands to an executor where it waits before
  // its run begins (Slurm's queue): held, no other worker takes it; the
  // state stays QUEUED (it is not running yet), the reason says where it
  // waits. Not a transition: no state event, no count. False when the job
  // is not a free QUEUED one.
  bool hold(const std::string& id, const std::string& reason);
  // Why a held job waits now (Slurm's pending reason): a QUEUED one keeps
  // its state and gets the reason and a log event saying it (none when the
  // reason is unchanged); a RUNNING one (resubmitted, or requeued by Slurm)
  // goes back to QUEUED, held. The transition to RUNNING when its run
  // begins is transition(QUEUED, RUNNING).
  void waiting(const std::string& id, const std::string& reason);
  // A held QUEUED job back in chuted's own queue (a restart found it held
  // by an executor that does not re-adopt). False when it was not held.
  bool release(const std::string& id, const std::string& reason);

  // ExtendJob: SUCCEEDED -> QUEUED under `spec_json` (JobStore::extend:
  // the spec changes with the state, and the job counts as unfetched
  // again), its events going on after their terminal one. False when the
  // job is not a SUCCEEDED one with its files.
  bool extend(const std::string& id, const std::string& spec_json, const std::string& reason);

  // The one repair of a crash between the store and the events: when the
  // job's last state event is not its state in the store, logs the
  // store's state and reason. True when it logged one.
  bool reconcile(const v1::Job& job);
  // For a job finished in the store: waits up to `wait` for its terminal
  // event (a worker logs it moments after the store), then reconciles.
  void await_terminal_event(const v1::Job& job, std::chrono::milliseconds wait);

 private:
  // The event of a change the store has made, and its count.
  void log_state(const std::string& id, v1::Job::State from, v1::Job::State to, const std::string& reason);
  void count(v1::Job::State from, v1::Job::State to);

  JobStore& store_;
  EventHub& hub_;
  Metrics* metrics_;
};

}  // namespace chute::server
