#include "server/event_hub.h"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "jobs/atomic_file.h"
#include "proto/chute/v1/job_state.h"
#include "server/job_store.h"

namespace chute::server {

struct EventHub::Log {
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<v1::JobEvent> events;  // events[i].seq() == i + 1
  bool ended = false;
  std::FILE* file = nullptr;
  ~Log() {
    if (file) std::fclose(file);
  }
};

EventHub::EventHub(std::filesystem::path jobs_dir) : jobs_dir_(std::move(jobs_dir)) {}
EventHub::~EventHub() = default;

std::shared_ptr<EventHub::Log> EventHub::log(const std::string& job_id, bool create) {
  std::lock_guard lock(mutex_);
  if (auto it = logs_.find(job_id); it != logs_.end()) return it->second;
  const auto path = jobs_dir_ / job_id / job::kEventsFile;
  // Not kept: the job may get its file later, from a writer.
  if (!create && !std::filesystem::exists(path)) return std::make_shared<Log>();
  auto& slot = logs_[job_id];
  slot = std::make_shared<Log>();
  // Reload what an earlier run of the daemon wrote. A torn last line (a
  // crash mid-write) is dropped; numbering continues after the last whole
  // event.
  std::ifstream in(path);
  std::string line;
  google::protobuf::util::JsonParseOptions opts;
  opts.ignore_unknown_fields = true;
  while (std::getline(in, line)) {
    v1::JobEvent e;
    if (!google::protobuf::util::JsonStringToMessage(line, &e, opts).ok() ||
        e.seq() != static_cast<std::int64_t>(slot->events.size()) + 1)
      break;
    // The last state change decides: an extended job went on after one.
    if (e.has_state()) slot->ended = is_terminal(e.state().state());
    slot->events.push_back(std::move(e));
  }
  in.close();
  if (in.bad()) spdlog::warn("job={} {}: unreadable", job_id, path.string());
  if (slot->ended) return slot;  // read only from now on
  open_for_appending(*slot, job_id);
  return slot;
}

void EventHub::open_for_appending(Log& slot, const std::string& job_id) {
  const auto path = jobs_dir_ / job_id / job::kEventsFile;
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
  // Rewrite the whole events so the file holds exactly the events kept
  // (a torn tail is gone), then append.
  std::string text;
  google::protobuf::util::JsonPrintOptions po;
  po.preserve_proto_field_names = true;
  for (const auto& e : slot.events) {
    std::string json;
    (void)google::protobuf::util::MessageToJsonString(e, &json, po);
    text += json + "\n";
  }
  try {
    job::write_file_atomically(path, text);
  } catch (const std::exception& e) {
    // The old file stays as it was; appending to it loses nothing.
    spdlog::error("job={} {}", job_id, e.what());
  }
  slot.file = std::fopen(path.c_str(), "ab");
  if (!slot.file) spdlog::error("job={} {}: cannot open for appending", job_id, path.string());
}

std::int64_t EventHub::reopen(const std::string& job_id, v1::Job::State state, const std::string& reason) {
  auto l = log(job_id, true);
  {
    std::lock_guard lock(mutex_);
    ended_last_seq_.erase(job_id);
  }
  std::int64_t seq = 0;
  {
    std::lock_guard lock(l->mutex);
    if (l->ended) {
      l->ended = false;
      if (!l->file) open_for_appending(*l, job_id);
    }
  }
  v1::JobEvent e;
  e.mutable_state()->set_state(state);
  e.mutable_state()->set_reason(reason);
  seq = append_to(*l, job_id, std::move(e));
  release(job_id, l);
  return seq;
}

void EventHub::release(const std::string& job_id, std::shared_ptr<Log>& held) {
  std::lock_guard lock(mutex_);
  const auto it = logs_.find(job_id);
  // Others get a Log only through log(), under mutex_: a count of two (the
  // map and `held`) means no reader or writer has it now.
  if (it != logs_.end() && it->second == held && held.use_count() == 2) {
    std::lock_guard inner(held->mutex);
    if (held->ended) {
      ended_last_seq_[job_id] = static_cast<std::int64_t>(held->events.size());
      logs_.erase(it);
    }
  }
  held.reset();
}

std::int64_t EventHub::append(const std::string& job_id, v1::JobEvent event) {
  auto l = log(job_id, true);
  const std::int64_t seq = append_to(*l, job_id, std::move(event));
  release(job_id, l);
  return seq;
}

std::int64_t EventHub::append_to(Log& l, const std::string& job_id, v1::JobEvent event) {
  std::lock_guard lock(l.mutex);
  if (l.ended) return 0;
  event.set_seq(static_cast<std::int64_t>(l.events.size()) + 1);
  event.set_time_unix_ms(now_unix_ms());
  if (event.has_state() && is_terminal(event.state().state())) l.ended = true;
  if (l.file) {
    std::string json;
    google::protobuf::util::JsonPrintOptions po;
    po.preserve_proto_field_names = true;
    (void)google::protobuf::util::MessageToJsonString(event, &json, po);
    json += '\n';
    // The event stays in memory for watchers either way; a full disk
    // costs the file its tail, which a restart then drops as torn.
    if (std::fwrite(json.data(), 1, json.size(), l.file) != json.size() || std::fflush(l.file) != 0)
      spdlog::error("job={} cannot append to {}", job_id, job::kEventsFile);
  }
  const std::int64_t seq = event.seq();
  l.events.push_back(std::move(event));
  if (l.ended && l.file) {
    std::fclose(l.file);
    l.file = nullptr;
  }
  l.changed.notify_all();
  return seq;
}

std::int64_t EventHub::append_state(const std::string& job_id, v1::Job::State state,
                                    const std::string& reason) {
  v1::JobEvent e;
  e.mutable_state()->set_state(state);
  e.mutable_state()->set_reason(reason);
  return append(job_id, std::move(e));
}

std::int64_t EventHub::append_log(const std::string& job_id, const std::string& level,
                                  const std::string& text) {
  v1::JobEvent e;
  e.mutable_log()->set_level(level);
  e.mutable_log()->set_text(text);
  return append(job_id, std::move(e));
}

EventHub::Batch EventHub::read(const std::string& job_id, std::int64_t after_seq,
                               std::chrono::milliseconds wait) {
  auto l = log(job_id, false);
  Batch b;
  {
    std::unique_lock lock(l->mutex);
    if (after_seq < 0) after_seq = 0;
    const auto have = [&] { return static_cast<std::int64_t>(l->events.size()) > after_seq; };
    if (!have() && !l->ended) l->changed.wait_for(lock, wait);
    for (auto i = static_cast<std::size_t>(after_seq); i < l->events.size(); ++i) b.events.push_back(l->events[i]);
    b.ended = l->ended;
  }
  release(job_id, l);
  return b;
}

std::int64_t EventHub::last_seq(const std::string& job_id) {
  {
    // GetJob and ListJobs ask for every job: ended ones need no reload.
    std::lock_guard lock(mutex_);
    const auto it = ended_last_seq_.find(job_id);
    if (it != ended_last_seq_.end() && !logs_.count(job_id)) return it->second;
  }
  auto l = log(job_id, false);
  std::int64_t seq = 0;
  {
    std::lock_guard lock(l->mutex);
    seq = static_cast<std::int64_t>(l->events.size());
  }
  release(job_id, l);
  return seq;
}

std::optional<v1::Job::State> EventHub::last_state(const std::string& job_id) {
  auto l = log(job_id, false);
  std::optional<v1::Job::State> state;
  {
    std::lock_guard lock(l->mutex);
    const auto it = std::find_if(l->events.rbegin(), l->events.rend(), [](const v1::JobEvent& e) { return e.has_state(); });
    if (it != l->events.rend()) state = it->state().state();
  }
  release(job_id, l);
  return state;
}

std::size_t EventHub::logs_in_memory() {
  std::lock_guard lock(mutex_);
  return logs_.size();
}

void EventHub::forget(const std::string& job_id) {
  std::shared_ptr<Log> gone;
  {
    std::lock_guard lock(mutex_);
    ended_last_seq_.erase(job_id);
    if (auto it = logs_.find(job_id); it != logs_.end()) {
      gone = std::move(it->second);
      logs_.erase(it);
    }
  }
  if (gone) {
    std::lock_guard inner(gone->mutex);
    gone->changed.notify_all();
  }
}

void EventHub::wake_all() {
  std::lock_guard lock(mutex_);
  for (auto& [id, l] : logs_) {
    std::lock_guard inner(l->mutex);
    l->changed.notify_all();
  }
}

}  // namespace chute::server
