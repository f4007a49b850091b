#include "server/retention.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

namespace chute::server {

namespace {

std::int64_t hours_to_ms(double hours) { return static_cast<std::int64_t>(hours * 3600.0 * 1000.0); }

}  // namespace

Retention::Retention(const Options& options, std::filesystem::path jobs_dir, JobStore& store, EventHub& hub)
    : options_(options), jobs_dir_(std::move(jobs_dir)), store_(store), hub_(hub) {}

Retention::~Retention() { stop(); }

void Retention::start() {
  // A tenth of the shorter retention, between half a second and a minute:
  // files outlive their time by at most that.
  const double shorter = std::min(options_.retention_hours, options_.unfetched_retention_hours) * 3600.0;
  const auto every = std::chrono::duration<double>(std::clamp(shorter / 10.0, 0.5, 60.0));
  thread_ = std::thread([this, every] {
    std::unique_lock lock(mutex_);
    while (!stop_) {
      lock.unlock();
      try {
        sweep();
      } catch (const std::exception& e) {
        spdlog::error("retention: {}", e.what());
      }
      lock.lock();
      wake_.wait_for(lock, every, [this] { return stop_; });
    }
  });
}

void Retention::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    wake_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
}

int Retention::sweep() {
  int removed = 0;
  for (const auto& id : store_.due_for_removal(now_unix_ms(), hours_to_ms(options_.retention_hours),
                                               hours_to_ms(options_.unfetched_retention_hours))) {
    const auto job = store_.get(id, false);
    std::error_code ec;
    std::filesystem::remove_all(jobs_dir_ / id, ec);
    if (ec) {
      // Tried again at the next sweep.
      spdlog::warn("job={} user={} cannot remove its files: {}", id, job ? job->owner() : "", ec.message());
      continue;
    }
    hub_.forget(id);
    store_.mark_removed(id);
    ++removed;
    spdlog::info("job={} user={} files removed after the retention time ({})", id, job ? job->owner() : "",
                 job && job->fetch_time_unix_ms() > 0 ? "fetched" : "never fetched");
  }
  return removed;
}

}  // namespace chute::server
