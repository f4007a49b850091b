#include "server/queue_forecast.h"

#include <deque>
#include <optional>

#include "server/fair_share.h"

namespace chute::server {

namespace {

struct Worker {
  double free_at = 0;  // seconds from now
  bool known = true;   // false: free_at is not known
  std::string owner;   // of the job it runs; "": idle
};

// The worker that frees first: those with a known time by time, then the
// unknown ones.
std::size_t first_free(const std::vector<Worker>& workers, std::optional<std::size_t> skip = std::nullopt,
                       bool busy_only = false) {
  std::size_t best = workers.size();
  for (std::size_t i = 0; i < workers.size(); ++i) {
    if (skip && *skip == i) continue;
    if (busy_only && workers[i].owner.empty()) continue;
    if (best == workers.size()) {
      best = i;
      continue;
    }
    const Worker& w = workers[i];
    const Worker& b = workers[best];
    if ((w.known && !b.known) || (w.known == b.known && w.known && w.free_at < b.free_at)) best = i;
  }
  return best;
}

}  // namespace

std::map<std::string, QueuePlace> forecast_queue(const std::vector<ForecastQueued>& queued,
                                                 const std::vector<ForecastRunning>& running, int workers,
                                                 const std::string& last_served, int max_running, double rate) {
  std::map<std::string, QueuePlace> out;
  std::map<std::string, std::deque<const ForecastQueued*>> queues;
  std::map<std::string, int> counts;
  for (const auto& q : queued) {
    queues[q.owner].push_back(&q);
    ++counts[q.owner];
  }
  std::vector<Worker> slots;
  for (const auto& r : running) slots.push_back({r.eta_seconds >= 0 ? r.eta_seconds : 0, r.eta_seconds >= 0, r.owner});
  while (static_cast<int>(slots.size()) < workers) slots.push_back({});
  if (slots.empty()) return out;
  std::string served = last_served;
  int position = 0;
  while (!counts.empty()) {
    const std::size_t i = first_free(slots);
    slots[i].owner.clear();  // its job ends
    std::map<std::string, int> busy;
    for (const auto& w : slots)
      if (!w.owner.empty()) ++busy[w.owner];
    const auto owner = next_owner(counts, busy, served, max_running);
    if (!owner) {
      // Every owner with queued jobs is at the running limit: this worker
      // waits for the next of the others' jobs to end.
      const std::size_t j = first_free(slots, i, true);
      if (j == slots.size()) break;  // cannot happen: then nobody is at a limit
      slots[j].owner.clear();
      slots[i].free_at = slots[j].free_at;
      slots[i].known = slots[j].known;
      continue;
    }
    auto& queue = queues[*owner];
    const ForecastQueued* job = queue.front();
    queue.pop_front();
    if (--counts[*owner] == 0) counts.erase(*owner);
    Worker& w = slots[i];
    out[job->id] = {++position, w.known ? w.free_at : -1};
    w.owner = *owner;
    if (w.known && rate > 0 && job->particle_steps > 0) w.free_at += job->particle_steps / rate;
    else w.known = false;
    served = *owner;
  }
  return out;
}

}  // namespace chute::server
