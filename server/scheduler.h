// The worker threads: each takes the oldest QUEUED job (compare-and-set to
// RUNNING in the store), runs it with run_job and records the outcome.
// Cancelling a queued job ends it at once; cancelling a running one sets its
// stop flag. drain() stops taking jobs and stops the running ones, which
// checkpoint and go back to QUEUED to continue at the next start.
#pragma once

#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server/event_hub.h"
#include "server/job_store.h"
#include "server/options.h"

namespace chute::server {

class Scheduler {
 public:
  Scheduler(const Options& options, std::filesystem::path jobs_dir, JobStore& store, EventHub& hub);
  ~Scheduler();  // drains

  // Puts jobs left RUNNING by a crash back in the queue. Call before start.
  void recover();
  void start();
  void wake();  // a job was queued
  // Throws NotFoundError. Returns the job as it is after the request (a
  // running job is still RUNNING until its worker has stopped it).
  v1::Job cancel(const std::string& id);
  // Returns once every worker has stopped.
  void drain();

 private:
  struct Running {
    std::atomic<bool> stop{false};
    bool cancelled = false;  // under mutex_
  };
  void work();

  const Options& options_;
  std::filesystem::path jobs_dir_;
  JobStore& store_;
  EventHub& hub_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool draining_ = false;
  std::map<std::string, std::shared_ptr<Running>> running_;
  std::vector<std::thread> workers_;
};

}  // namespace chute::server
