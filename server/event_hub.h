// Each job's events, numbered 1, 2, 3, ... and kept in memory and in
// DATA_DIR/jobs/<id>/events.jsonl (one JobEvent per line, protobuf JSON), so
// that numbering continues across restarts. Writers (workers, the
// scheduler) only append and notify; readers (WatchJob streams) copy what
// they have not seen yet at their own pace, so a slow watcher never slows a
// job. Thread-safe.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "chute/v1/chute_service.pb.h"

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

  struct Batch {
    std::vector<v1::JobEvent> events;
    bool ended = false;  // the job's terminal event is in or before this batch
  };
  // The events after `after_seq`; when there are none yet, waits up to
  // `wait` for one (or for wake_all).
  Batch read(const std::string& job_id, std::int64_t after_seq, std::chrono::milliseconds wait);
  std::int64_t last_seq(const std::string& job_id);
  // Wakes every waiting reader (shutdown).
  void wake_all();

 private:
  struct Log;
  std::shared_ptr<Log> log(const std::string& job_id);

  std::filesystem::path jobs_dir_;
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Log>> logs_;
};

inline constexpr const char* kEventsFileName = "events.jsonl";

}  // namespace chute::server
