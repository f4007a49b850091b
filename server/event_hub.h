// Each job's events, numbered 1, 2, 3, ... and kept in
// DATA_DIR/jobs/<id>/events.jsonl (one JobEvent per line, protobuf JSON), so
// that numbering continues across restarts, and in memory while the job is
// live or watched: an ended job's events are dropped from memory (and its
// file closed) once nobody reads them, and loaded again for a later
// watcher, so that a daemon that has run thousands of jobs holds only the
// live ones. Writers (workers, the scheduler) only append and notify;
// readers (WatchJob streams) copy what they have not seen yet at their own
// pace, so a slow watcher never slows a job. Thread-safe.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "chute/v1/chute_service.pb.h"
#include "jobs/job_dir.h"  // job::kEventsFile

namespace chute::server {

class EventHub {
 public:
  explicit EventHub(std::filesystem::path jobs_dir);
  ~EventHub();

  // Sets seq and time, stores and publishes the event; returns its seq.
  // A job's events end with its terminal state change: later appends are
  // dropped (and return 0).
  std::int64_t append(const std::string& job_id, v1::JobEvent event);
  std::int64_t append_state(const std::string& job_id, v1::Job::State state, const std::string& reason);
  std::int64_t append_log(const std::string& job_id, const std::string& level, const std::string& text);
  // An ended job's events go on (an extended job, back in `state`): appends
  // the state change after its terminal event, numbered on, and accepts
  // later appends again.
  std::int64_t reopen(const std::string& job_id, v1::Job::State state, const std::string& reason);

  struct Batch {
    std::vector<v1::JobEvent> events;
    bool ended = false;  // the job's terminal event is in or before this batch
  };
  // The events after `after_seq`; when there are none yet, waits up to
  // `wait` for one (or for wake_all).
  Batch read(const std::string& job_id, std::int64_t after_seq, std::chrono::milliseconds wait);
  std::int64_t last_seq(const std::string& job_id);
  // The state of the job's last state event; nullopt when it has none.
  std::optional<v1::Job::State> last_state(const std::string& job_id);
  // Wakes every waiting reader (shutdown).
  void wake_all();
  // Jobs whose events are in memory now (for tests of the eviction).
  std::size_t logs_in_memory();
  // Drops what is kept in memory of the job (its files were removed).
  // Readers (read, last_seq) never create a job's files: a job without
  // them has no events.
  void forget(const std::string& job_id);

 private:
  struct Log;
  // `create`: a writer's, loading or creating the job's events file. A
  // reader's finds no events of a job that has no file.
  std::shared_ptr<Log> log(const std::string& job_id, bool create);
  std::int64_t append_to(Log& l, const std::string& job_id, v1::JobEvent event);
  // Rewrites the job's events file from l.events and opens it for appends.
  void open_for_appending(Log& l, const std::string& job_id);
  // Drops an ended log from memory when `held` is its only user besides
  // the map; remembers its last seq.
  void release(const std::string& job_id, std::shared_ptr<Log>& held);

  std::filesystem::path jobs_dir_;
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Log>> logs_;
  std::map<std::string, std::int64_t> ended_last_seq_;  // of logs dropped from memory
};

}  // namespace chute::server
