// A job's events as its run on another machine writes them: DIR/
// run-events.jsonl, one JobEvent a line (protobuf JSON), numbered 1, 2, 3,
// ... by the run itself across all its runs (a requeued run continues the
// numbering), and fsync'd line by line so that a reader on another host of
// a shared file system sees whole lines in order. chuted follows the file
// and republishes each event into its EventHub, which gives it the job's
// own seq: WatchJob cannot tell such a job from a local worker's.
//
// A killed run may leave a torn last line: the next run cuts it off before
// it appends; the reader never consumes a line without its newline, so it
// never sees one. How far chuted has republished is kept in
// DIR/run-events.cursor, written after each batch; a daemon killed between
// a batch and its cursor finds the batch's head already in its hub (see
// SlurmExecutor) and skips it, so nothing is published twice or lost.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "chute/v1/chute_service.pb.h"
#include "jobs/job_dir.h"

namespace chute::server {

class EventFileWriter {
 public:
  // Opens (creating) the file, cutting off a torn last line. Throws
  // std::runtime_error.
  explicit EventFileWriter(const std::filesystem::path& job_dir);
  ~EventFileWriter();
  EventFileWriter(const EventFileWriter&) = delete;
  EventFileWriter& operator=(const EventFileWriter&) = delete;
  // Numbers, writes and syncs the event. Throws std::runtime_error.
  void append(v1::JobEvent event);

 private:
  std::FILE* file_ = nullptr;
  std::int64_t seq_ = 0;
};

class EventFileReader {
 public:
  // From the start of the file, or from where `cursor` (a cursor file's
  // text) says a reader stopped.
  explicit EventFileReader(std::filesystem::path job_dir);
  // The whole lines added since the last call, in order. A line that does
  // not parse or breaks the numbering stops the reading there (it is
  // returned again, whole, by a later call once fixed: never skipped).
  std::vector<v1::JobEvent> read_new();
  // Reads the cursor file, if any (a missing or malformed one: the start).
  void load_cursor();
  // Writes where the reader is to the cursor file (atomically).
  void save_cursor() const;
  std::int64_t last_seq() const { return seq_; }

 private:
  std::filesystem::path dir_;
  std::int64_t offset_ = 0;  // of the first line not yet consumed
  std::int64_t seq_ = 0;     // of the last line consumed
};

// job::kRunOutcomeFile: what the run on the node ended with, "finished",
// "stopped" (a signal asked it to; it checkpointed) or "failed", a
// newline, the reason. Written atomically; read (an empty kind when there
// is none).
void write_run_outcome(const std::filesystem::path& job_dir, const std::string& kind, const std::string& reason);
struct RunOutcome {
  std::string kind;  // "", "finished", "stopped", "failed"
  std::string reason;
};
RunOutcome read_run_outcome(const std::filesystem::path& job_dir);

}  // namespace chute::server
