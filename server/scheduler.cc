#include "server/scheduler.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <set>

#include "core/checkpoint.h"
#include "core/validation_error.h"
#include "server/fair_share.h"
#include "jobs/extend_spec.h"
#include "jobs/job_spec_json.h"
#include "jobs/run_in_dir.h"
#include "jobs/spec_convert.h"
#include "server/job_runner.h"
#include "server/service_errors.h"

namespace chute::server {

Scheduler::Scheduler(const Options& options, std::filesystem::path jobs_dir, JobStore& store, EventHub& hub,
                     Metrics* metrics, std::unique_ptr<Executor> executor)
    : options_(options), jobs_dir_(std::move(jobs_dir)), store_(store), hub_(hub), metrics_(metrics),
      lifecycle_(store, hub, metrics),
      executor_(executor ? std::move(executor) : std::make_unique<LocalExecutor>(options, hub, store, metrics)) {}

Scheduler::~Scheduler() { drain(); }

void Scheduler::drop_checkpoint(const std::string& id) const {
  std::error_code ignored;
  std::filesystem::remove(jobs_dir_ / id / job::kCheckpointFile, ignored);
}

void Scheduler::recover() {
  for (const auto& id : store_.ids_in_state(v1::Job::RUNNING)) {
    if (executor_->adopts_running()) {
      // It ran on in Slurm; a cancel accepted before the crash is the
      // executor's to carry out (the store still has it).
      spdlog::info("job={} re-adopting the job the daemon left running", id);
      adopt_.push_back(id);
      continue;
    }
    // CancelJob answered OK for it, but the crash came before its worker
    // had stopped it: the cancel holds, the job does not run again.
    const bool cancelled = store_.cancel_requested(id);
    const auto to = cancelled ? v1::Job::CANCELLED : v1::Job::QUEUED;
    const std::string reason = cancelled ? "cancelled (the daemon restarted before the job stopped)"
                                         : "requeued after the daemon stopped while it ran";
    if (lifecycle_.transition(id, v1::Job::RUNNING, to, reason)) {
      const auto job = store_.get(id, false);
      spdlog::info("job={} user={} {}", id, job ? job->owner() : "", reason);
      if (cancelled) drop_checkpoint(id);
    }
  }
  // Held in QUEUED by a worker of the earlier daemon: handed to Slurm,
  // where it may wait or run still (re-adopted, as a RUNNING one), or, with
  // an executor that does not re-adopt, back in the queue.
  for (const auto& id : store_.ids_held()) {
    if (executor_->adopts_running()) {
      spdlog::info("job={} re-adopting the job the daemon left waiting in its executor", id);
      adopt_.push_back(id);
    } else if (store_.cancel_requested(id)) {
      (void)lifecycle_.transition(id, v1::Job::QUEUED, v1::Job::CANCELLED,
                                  "cancelled (the daemon restarted before the job stopped)");
    } else {
      (void)lifecycle_.release(id, "back in the queue: the daemon restarted with an executor that does not re-adopt");
    }
  }
  // A crash between a state change in the store and its event (a submit
  // stored but not announced, say, which no worker would ever claim).
  for (const auto state : {v1::Job::QUEUED, v1::Job::RUNNING})
    for (const auto& id : store_.ids_in_state(state))
      if (const auto job = store_.get(id, false)) lifecycle_.reconcile(*job);
}

void Scheduler::start() {
  for (int i = 0; i < executor_->slots(); ++i) workers_.emplace_back([this] { work(); });
}

void Scheduler::wake() {
  std::lock_guard lock(mutex_);
  wake_.notify_all();
}

v1::Job Scheduler::cancel(const std::string& id) {
  {
    std::lock_guard lock(mutex_);
    if (auto it = running_.find(id); it != running_.end()) {
      // In the store before the answer, so that a crash from here on
      // cannot lose it (see recover()); the flag only after it, so that a
      // failed write stops nothing and the caller gets the error. The job
      // is RUNNING in the store while it is in running_ (both change
      // under mutex_).
      store_.request_cancel(id);
      it->second->stop = true;
    } else if (store_.request_cancel(id)) {
      // RUNNING but in no worker's hands: re-adopted, waiting for one; it
      // carries out the cancel when it takes the job.
    } else {
      (void)lifecycle_.transition(id, v1::Job::QUEUED, v1::Job::CANCELLED, "cancelled while queued");
    }
  }
  auto job = store_.get(id);
  if (!job) throw NotFoundError("no job " + id);
  return *job;
}

int Scheduler::cancel_unfinished(const std::vector<v1::Job>& jobs) {
  int cancelled = 0;
  for (const bool running : {false, true})
    for (const auto& j : jobs)
      if (!is_terminal(j.state()) && (j.state() == v1::Job::RUNNING) == running) {
        (void)cancel(j.id());
        ++cancelled;
      }
  return cancelled;
}

v1::Job Scheduler::extend(const std::string& id, double more_sample_tau) {
  if (!std::isfinite(more_sample_tau) || !(more_sample_tau > 0.0))
    throw BadRequestError("sample_tau = " + format_number(more_sample_tau) +
                          " is out of range: allowed (0, inf), the tau of sampling to add");
  auto job = store_.get(id, false);
  if (!job) throw NotFoundError("no job " + id);
  if (job->state() != v1::Job::SUCCEEDED)
    throw PreconditionError("job " + id + " is " + state_name(job->state()) +
                            ": only a SUCCEEDED job can be extended");
  const auto final_state = jobs_dir_ / id / job::kFinalStateFile;
  if (job->removed_time_unix_ms() > 0 || !std::filesystem::exists(final_state))
    throw PreconditionError("job " + id +
                            " has no final state to go on from (its files were removed, or a chuted "
                            "that kept none ran it)");
  // The spec the final state was reached under.
  const job::FilledJob extended =
      job::extended_job(read_checkpoint(final_state.string()).spec_json, more_sample_tau, "sample_tau",
                        jobs_dir_ / id);
  const std::string spec = job::job_spec_to_json(extended.spec);
  char reason[96];
  std::snprintf(reason, sizeof reason, "extended by %g tau of sampling", more_sample_tau);
  std::optional<v1::Job> now;
  {
    // Under mutex_, as take_next(): no worker claims the job between the
    // store's QUEUED and its QUEUED event, and the answer is the job as
    // this call left it (QUEUED), not as a worker may have taken it since.
    std::lock_guard lock(mutex_);
    if (!lifecycle_.extend(id, spec, reason))
      throw PreconditionError("job " + id + " changed state meanwhile; look again");
    now = store_.get(id);
    wake_.notify_all();
  }
  queued(id, extended.config);
  spdlog::info("job={} user={} {}", id, job->owner(), reason);
  if (!now) throw NotFoundError("no job " + id);
  return *now;
}

void Scheduler::drain() {
  {
    std::lock_guard lock(mutex_);
    draining_ = true;
    for (auto& [id, r] : running_) r->stop = true;
    wake_.notify_all();
  }
  for (auto& t : workers_)
    if (t.joinable()) t.join();
  workers_.clear();
}

bool Scheduler::disk_low() {
  if (options_.min_free_disk_mb <= 0) return false;
  std::error_code ec;
  const auto space = std::filesystem::space(jobs_dir_, ec);
  const bool low = !ec && static_cast<std::int64_t>(space.available / (1024 * 1024)) < options_.min_free_disk_mb;
  if (low != disk_low_) {
    if (low)
      spdlog::warn("free disk under --min-free-disk-mb {} MB: queued jobs wait until space is freed",
                   options_.min_free_disk_mb);
    else
      spdlog::info("free disk above --min-free-disk-mb again: queued jobs run");
  }
  disk_low_ = low;
  return low;
}

std::optional<Scheduler::Taken> Scheduler::take_next() {
  while (!adopt_.empty()) {
    const std::string id = adopt_.front();
    adopt_.pop_front();
    const auto job = store_.get(id, false);
    // RUNNING, or QUEUED held (recover() queued only those).
    if (job && (job->state() == v1::Job::RUNNING || job->state() == v1::Job::QUEUED))
      return Taken{id, job->owner(), job->create_time_unix_ms(), false, true, job->state() == v1::Job::RUNNING};
  }
  // A held job (waiting in Slurm) is out of chuted's queue and counts as
  // its owner's running one: it has its place in Slurm.
  const auto queued = store_.count_in_queue_by_owner();
  if (queued.empty()) return std::nullopt;
  // A job started on a full disk would only fail writing its checkpoints.
  if (disk_low()) return std::nullopt;
  const auto owner =
      next_owner(queued, store_.count_in_slots_by_owner(), last_served_, options_.max_running_per_user);
  if (!owner) return std::nullopt;  // every owner with queued jobs is at the running limit
  const auto id = store_.next_queued_of(*owner);
  // A job is claimed only once its QUEUED event is logged, so that its
  // events never begin with RUNNING: SubmitJob stores the job first and
  // logs the event a moment later (then wakes the workers).
  if (!id || hub_.last_seq(*id) == 0) return std::nullopt;
  const auto job = store_.get(*id, false);
  // An executor whose jobs wait elsewhere first (Slurm) gets the job
  // still QUEUED, held; it says when the run begins.
  const bool starts = executor_->starts_when_taken();
  if (!job || !(starts ? lifecycle_.transition(*id, v1::Job::QUEUED, v1::Job::RUNNING, "running")
                       : lifecycle_.hold(*id, "waiting to be submitted")))
    return std::nullopt;
  last_served_ = *owner;
  return Taken{*id, *owner, job->create_time_unix_ms(), job->start_time_unix_ms() == 0, false, starts};
}

void Scheduler::work() {
  for (;;) {
    Taken taken;
    std::shared_ptr<Running> running;
    {
      std::unique_lock lock(mutex_);
      if (draining_) return;
      auto next = take_next();
      if (!next) {
        // Woken by a submit or by a job's end (which may free an owner
        // at the running limit); the timeout is a safety net only.
        wake_.wait_for(lock, std::chrono::seconds(2));
        continue;
      }
      taken = std::move(*next);
      running = std::make_shared<Running>();
      running_[taken.id] = running;
    }
    const std::string& id = taken.id;
    const auto started = std::chrono::steady_clock::now();
    if (metrics_ && taken.first_start) metrics_->observe_wait(static_cast<double>(now_unix_ms() - taken.create_ms) / 1e3);
    if (!taken.adopting) spdlog::info("job={} user={} running", id, taken.owner);
    std::string spec_json;
    JobOutcome outcome;
    try {
      spec_json = store_.spec_json(id);
      ExecutorJob job;
      job.id = id;
      job.owner = taken.owner;
      job.dir = jobs_dir_ / id;
      job.spec_json = spec_json;
      job.adopting = taken.adopting;
      job.running = taken.running;
      job.config = take_config(id);
      // Under mutex_, as every change of a job a worker holds (see cancel()).
      job.waiting = [this, id](const std::string& reason) {
        std::lock_guard lock(mutex_);
        lifecycle_.waiting(id, reason);
      };
      job.started = [this, id](const std::string& reason) {
        std::lock_guard lock(mutex_);
        (void)lifecycle_.transition(id, v1::Job::QUEUED, v1::Job::RUNNING, reason);
      };
      outcome = executor_->run(job, running->stop);
    } catch (const std::exception& e) {
      outcome.failed = true;
      outcome.reason = e.what();
    }
    v1::Job::State to;
    std::string reason;
    {
      std::lock_guard lock(mutex_);
      running_.erase(id);
      if (outcome.detached) {
        // Runs on in Slurm while the daemon stops; the next start re-adopts it.
        wake_.notify_all();
        continue;
      }
      // One rule for a cancel that meets the job's end: a cancel accepted
      // (CancelJob answered OK, the store has cancel_requested) before the
      // worker records the outcome wins, whatever the run did: the job
      // ends CANCELLED, even if it had just finished (its results stay on
      // disk but are not served) or failed. A cancel after that finds the
      // job terminal and changes nothing. cancel() and this block both run
      // under mutex_, so the one is wholly before the other; the store
      // tells which, as it tells recover() after a crash.
      const bool cancelled = store_.cancel_requested(id);
      if (cancelled) {
        to = v1::Job::CANCELLED;
        reason = "cancelled while running";
        if (outcome.failed) reason += " (it had just failed: " + outcome.reason + ")";
        else if (!outcome.stopped) reason += " (it had just finished)";
        drop_checkpoint(id);
      } else if (outcome.cancelled) {
        to = v1::Job::CANCELLED;
        reason = outcome.reason;
        drop_checkpoint(id);
      } else if (outcome.failed) {
        to = v1::Job::FAILED;
        reason = outcome.reason;
      } else if (outcome.stopped) {
        to = v1::Job::QUEUED;
        reason = "the daemon stopped; continues from its checkpoint at the next start";
      } else {
        to = v1::Job::SUCCEEDED;
        reason = outcome.reason;
      }
      // Under the lock, so that a cancel sees either the running job or
      // the state it ends in. A job still QUEUED (held: it never left
      // Slurm's queue) ends from there; an executor reports a run's start
      // before its outcome (executor.h), so a finished one is RUNNING.
      const auto now = store_.get(id, false);
      const auto from = now ? now->state() : v1::Job::RUNNING;
      if (from == v1::Job::QUEUED && to == v1::Job::QUEUED)
        (void)lifecycle_.release(id, reason);
      else
        (void)lifecycle_.transition(id, from, to, reason);
      // Another worker may be waiting for this owner's running count to drop.
      wake_.notify_all();
    }
    if (metrics_) {
      metrics_->job_stopped(id);
      metrics_->observe_run(to, std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
    }
    if (to == v1::Job::FAILED)
      spdlog::warn("job={} user={} FAILED ({})", id, taken.owner, reason);
    else
      spdlog::info("job={} user={} {} ({})", id, taken.owner, state_name(to), reason);
  }
}

void Scheduler::queued(const std::string& id, RunConfig config) {
  std::lock_guard lock(forecast_mutex_);
  costs_[id] = job::job_cost(config);
  configs_[id] = std::move(config);
}

std::optional<RunConfig> Scheduler::take_config(const std::string& id) {
  std::lock_guard lock(forecast_mutex_);
  const auto it = configs_.find(id);
  if (it == configs_.end()) return std::nullopt;
  RunConfig config = std::move(it->second);
  configs_.erase(it);
  return config;
}

job::JobCost Scheduler::cost_of(const std::string& id) {
  if (auto it = costs_.find(id); it != costs_.end()) return it->second;
  job::JobCost cost;
  try {
    cost = job::job_cost(job::stored_job(store_.spec_json(id), jobs_dir_ / id).config);
  } catch (const std::exception& e) {
    // Validated at submit; a spec that no longer parses only loses its ETA.
    spdlog::debug("job={}: no cost for the queue forecast: {}", id, e.what());
  }
  costs_[id] = cost;
  return cost;
}

std::map<std::string, QueuePlace> Scheduler::forecast() {
  std::string served;
  {
    std::lock_guard lock(mutex_);
    served = last_served_;
  }
  auto all_in = [&](v1::Job::State state) {
    std::vector<v1::Job> jobs;
    std::string token;
    do {
      auto page = store_.list({state}, "", token, 1000);
      for (auto& j : page.jobs) jobs.push_back(std::move(j));
      token = page.next_token;
    } while (!token.empty());
    return jobs;
  };
  // A held job (waiting in Slurm) has left chuted's queue: it holds a
  // slot, as a running one whose end is not known.
  std::vector<v1::Job> held_jobs;
  auto queued_jobs = all_in(v1::Job::QUEUED);
  {
    const auto held = store_.ids_held();
    const std::set<std::string> held_ids(held.begin(), held.end());
    const auto is_held = [&](const v1::Job& j) { return held_ids.count(j.id()) > 0; };
    std::copy_if(queued_jobs.begin(), queued_jobs.end(), std::back_inserter(held_jobs), is_held);
    queued_jobs.erase(std::remove_if(queued_jobs.begin(), queued_jobs.end(), is_held), queued_jobs.end());
  }
  const auto running_jobs = all_in(v1::Job::RUNNING);
  // Oldest first from the store; within an owner higher priority first,
  // as JobStore::next_queued_of takes them.
  std::stable_sort(queued_jobs.begin(), queued_jobs.end(),
                   [](const v1::Job& a, const v1::Job& b) { return a.priority() > b.priority(); });
  std::lock_guard lock(forecast_mutex_);
  std::vector<ForecastRunning> running;
  std::map<std::string, job::JobCost> kept;
  double rate_sum = 0;
  int rates = 0;
  for (const auto& j : running_jobs) {
    const auto cost = cost_of(j.id());
    kept[j.id()] = cost;
    ForecastRunning r{j.owner(), -1};
    if (j.live().has_progress()) {
      const auto& p = j.live().progress();
      if (p.eta_seconds() > 0 || p.phase() == "done") r.eta_seconds = p.eta_seconds();
      // The rate of one job: steps per second times the spheres each step
      // moves (what its cost counts), averaged over the running jobs.
      if (p.steps_per_second() > 0 && cost.flowing_particles > 0) {
        rate_sum += p.steps_per_second() * static_cast<double>(cost.flowing_particles);
        ++rates;
      }
    }
    running.push_back(std::move(r));
  }
  for (const auto& j : held_jobs) {
    kept[j.id()] = cost_of(j.id());
    running.push_back({j.owner(), -1});
  }
  if (rates > 0) rate_ = rate_sum / rates;  // else the last measured stays
  std::vector<ForecastQueued> queued;
  for (const auto& j : queued_jobs) {
    const auto cost = cost_of(j.id());
    kept[j.id()] = cost;
    queued.push_back({j.id(), j.owner(), cost.particle_steps});
  }
  costs_ = std::move(kept);  // the ended jobs' go
  for (auto it = configs_.begin(); it != configs_.end();)  // and the cancelled queued ones'
    it = costs_.count(it->first) ? std::next(it) : configs_.erase(it);
  return forecast_queue(queued, running, options_.workers, served, options_.max_running_per_user, rate_.load());
}

}  // namespace chute::server
