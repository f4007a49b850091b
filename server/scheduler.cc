#include "server/scheduler.h"

#include <spdlog/spdlog.h>

#include "server/job_runner.h"
#include "server/service_errors.h"

namespace chute::server {

Scheduler::Scheduler(const Options& options, std::filesystem::path jobs_dir, JobStore& store, EventHub& hub)
    : options_(options), jobs_dir_(std::move(jobs_dir)), store_(store), hub_(hub) {}

Scheduler::~Scheduler() { drain(); }

void Scheduler::recover() {
  for (const auto& id : store_.ids_in_state(v1::Job::RUNNING)) {
    const std::string reason = "requeued after the daemon stopped while it ran";
    if (store_.transition(id, {v1::Job::RUNNING}, v1::Job::QUEUED, reason)) {
      spdlog::info("job {}: {}", id, reason);
      hub_.append_state(id, v1::Job::QUEUED, reason);
    }
  }
}

void Scheduler::start() {
  for (int i = 0; i < options_.workers; ++i) workers_.emplace_back([this] { work(); });
}

void Scheduler::wake() {
  std::lock_guard lock(mutex_);
  wake_.notify_all();
}

v1::Job Scheduler::cancel(const std::string& id) {
  {
    std::lock_guard lock(mutex_);
    if (auto it = running_.find(id); it != running_.end()) {
      it->second->cancelled = true;
      it->second->stop = true;
    } else if (store_.transition(id, {v1::Job::QUEUED}, v1::Job::CANCELLED, "cancelled while queued")) {
      hub_.append_state(id, v1::Job::CANCELLED, "cancelled while queued");
    }
  }
  auto job = store_.get(id);
  if (!job) throw NotFoundError("no job " + id);
  return *job;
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

void Scheduler::work() {
  for (;;) {
    std::string id;
    std::shared_ptr<Running> running;
    {
      std::unique_lock lock(mutex_);
      if (draining_) return;
      const auto next = store_.oldest_queued();
      if (!next) {
        // Woken by a submit; the timeout is a safety net only.
        wake_.wait_for(lock, std::chrono::seconds(2));
        continue;
      }
      if (!store_.transition(*next, {v1::Job::QUEUED}, v1::Job::RUNNING, "running")) continue;
      id = *next;
      running = std::make_shared<Running>();
      running_[id] = running;
    }
    hub_.append_state(id, v1::Job::RUNNING, "running");
    spdlog::info("job {}: running", id);
    std::string spec_json;
    JobOutcome outcome;
    try {
      spec_json = store_.spec_json(id);
      outcome = run_job(id, jobs_dir_ / id, spec_json, options_, running->stop, hub_, store_);
    } catch (const std::exception& e) {
      outcome.failed = true;
      outcome.reason = e.what();
    }
    v1::Job::State to;
    std::string reason;
    {
      std::lock_guard lock(mutex_);
      running_.erase(id);
      if (outcome.failed) {
        to = v1::Job::FAILED;
        reason = outcome.reason;
      } else if (outcome.stopped && running->cancelled) {
        to = v1::Job::CANCELLED;
        reason = "cancelled while running";
        std::error_code ignored;
        std::filesystem::remove(jobs_dir_ / id / kJobCheckpointFile, ignored);
      } else if (outcome.stopped) {
        to = v1::Job::QUEUED;
        reason = "the daemon stopped; continues from its checkpoint at the next start";
      } else {
        to = v1::Job::SUCCEEDED;
        reason = outcome.reason;
      }
      // Under the lock, so that a cancel sees either the running job or
      // the state it ends in. The store first: a watcher that has seen the
      // terminal event finds the job finished in GetJob and FetchResults.
      store_.transition(id, {v1::Job::RUNNING}, to, reason);
      hub_.append_state(id, to, reason);
    }
    spdlog::info("job {}: {} ({})", id, state_name(to), reason);
  }
}

}  // namespace chute::server
