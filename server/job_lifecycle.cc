#include "server/job_lifecycle.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <iterator>

namespace chute::server {

bool transition_allowed(v1::Job::State from, v1::Job::State to) {
  return std::any_of(std::begin(kJobTransitions), std::end(kJobTransitions),
                     [&](const JobTransition& t) { return t.from == from && t.to == to; });
}

JobLifecycle::JobLifecycle(JobStore& store, EventHub& hub, Metrics* metrics)
    : store_(store), hub_(hub), metrics_(metrics) {}

void JobLifecycle::count(v1::Job::State from, v1::Job::State to) {
  if (metrics_) metrics_->count_transition(from, to);
}

void JobLifecycle::submitted(const std::string& id) {
  log_state(id, v1::Job::STATE_UNSPECIFIED, v1::Job::QUEUED, "submitted");
}

bool JobLifecycle::transition(const std::string& id, v1::Job::State from, v1::Job::State to,
                              const std::string& reason, bool held) {
  if (!transition_allowed(from, to))
    throw IllegalTransitionError("job " + id + ": no transition from " + state_name(from) + " to " + state_name(to));
  // The store first: a watcher that has seen the event finds the job in
  // its new state in GetJob and FetchResults.
  if (!store_.transition(id, {from}, to, reason, held)) return false;
  log_state(id, from, to, reason);
  return true;
}

void JobLifecycle::log_state(const std::string& id, v1::Job::State from, v1::Job::State to,
                             const std::string& reason) {
  // A finished job's events end with its terminal one; going on from
  // there (an extended job) reopens them, numbered on.
  if (is_terminal(from))
    hub_.reopen(id, to, reason);
  else
    hub_.append_state(id, to, reason);
  count(from, to);
}

bool JobLifecycle::hold(const std::string& id, const std::string& reason) { return store_.hold(id, reason); }

void JobLifecycle::waiting(const std::string& id, const std::string& reason) {
  if (store_.set_wait_reason(id, reason))
    hub_.append_log(id, "info", reason);
  else
    (void)transition(id, v1::Job::RUNNING, v1::Job::QUEUED, reason, true);
}

bool JobLifecycle::release(const std::string& id, const std::string& reason) {
  if (!store_.release(id, reason)) return false;
  hub_.append_log(id, "info", reason);
  return true;
}

bool JobLifecycle::extend(const std::string& id, const std::string& spec_json, const std::string& reason) {
  if (!store_.extend(id, spec_json, reason)) return false;
  log_state(id, v1::Job::SUCCEEDED, v1::Job::QUEUED, reason);
  return true;
}

bool JobLifecycle::reconcile(const v1::Job& job) {
  const auto logged = hub_.last_state(job.id());
  if (logged == job.state()) return false;
  spdlog::warn("job={} {} in the store but not in its events (a crash came in between); logging it", job.id(),
               state_name(job.state()));
  // An extended job whose events still end with SUCCEEDED: they go on.
  if (logged && is_terminal(*logged) && !is_terminal(job.state()))
    hub_.reopen(job.id(), job.state(), job.reason());
  else
    hub_.append_state(job.id(), job.state(), job.reason());
  return true;
}

void JobLifecycle::await_terminal_event(const v1::Job& job, std::chrono::milliseconds wait) {
  if (!is_terminal(job.state())) return;
  const auto until = std::chrono::steady_clock::now() + wait;
  while (!hub_.read(job.id(), hub_.last_seq(job.id()), std::chrono::milliseconds(100)).ended)
    if (std::chrono::steady_clock::now() >= until) {
      // Appending after the terminal event is a no-op, so a worker that
      // was only slow loses nothing.
      reconcile(job);
      return;
    }
}

}  // namespace chute::server
