// Removes the files of finished jobs after the retention time: a job whose
// results were fetched loses DATA_DIR/jobs/<id>/ --retention-hours after
// the first complete fetch, one never fetched (FAILED and CANCELLED ones
// included) --unfetched-retention-hours after it ended. The job's row in
// the store stays (state, reason, times; removed_time set) so that ls and
// status still show it. A thread sweeps now and then.
#pragma once

#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <thread>

#include "server/event_hub.h"
#include "server/job_store.h"
#include "server/options.h"

namespace chute::server {

class Retention {
 public:
  Retention(const Options& options, std::filesystem::path jobs_dir, JobStore& store, EventHub& hub);
  ~Retention();  // stops

  void start();
  void stop();
  // One pass; returns how many jobs' files it removed.
  int sweep();

 private:
  const Options& options_;
  std::filesystem::path jobs_dir_;
  JobStore& store_;
  EventHub& hub_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace chute::server
