// Every job the daemon knows, in SQLite (WAL) at DATA_DIR/jobs.db: id,
// request_id (unique), owner, name, the filled spec as JSON, state, reason,
// timestamps and the latest live statistics. The store is the truth about a
// job's state; state changes are compare-and-set so that a cancel and a
// worker cannot both win. Thread-safe.
#pragma once

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "chute/v1/chute_service.pb.h"

struct sqlite3;

namespace chute::server {

std::int64_t now_unix_ms();

class JobStore {
 public:
  // Opens (creating) the database. Throws std::runtime_error.
  explicit JobStore(const std::string& path);
  ~JobStore();
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;

  struct Inserted {
    v1::Job job;
    bool created = false;
  };
  // A new QUEUED job, or the existing one with this request_id. Throws
  // QueueFullError when `queue_limit` jobs are queued already.
  Inserted insert(const std::string& request_id, const std::string& owner,
                  const std::string& name, const std::string& spec_json, int queue_limit);

  // Without `with_spec` the spec is left empty.
  std::optional<v1::Job> get(const std::string& id, bool with_spec = true);
  std::string spec_json(const std::string& id);

  struct Page {
    std::vector<v1::Job> jobs;
    std::string next_token;
  };
  // Oldest first. Throws BadRequestError for a malformed token.
  Page list(const std::vector<v1::Job::State>& states, const std::string& owner,
            const std::string& page_token, int page_size);

  // Sets the state if it is one of `from`; false otherwise. RUNNING sets the
  // start time, a terminal state the end time.
  bool transition(const std::string& id, std::initializer_list<v1::Job::State> from,
                  v1::Job::State to, const std::string& reason);

  std::optional<std::string> oldest_queued();
  std::vector<std::string> ids_in_state(v1::Job::State state);
  int count_in_state(v1::Job::State state);
  void set_live(const std::string& id, const v1::LiveStats& live);

 private:
  void exec(const char* sql);
  v1::Job row_to_job(void* stmt, bool with_spec);

  std::mutex mutex_;
  sqlite3* db_ = nullptr;
};

bool is_terminal(v1::Job::State state);
// "QUEUED", "RUNNING", ...
std::string state_name(v1::Job::State state);

}  // namespace chute::server
