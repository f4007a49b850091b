// chuted's calls to Slurm's commands (sbatch, squeue, sacct, scancel,
// sinfo), each a child process with a deadline, its output parsed here and
// nowhere else. Slurm's own environment (SLURM_CONF, PATH) is inherited.
// The state of all of chuted's Slurm jobs comes from one rate-limited poll
// (SlurmPoller): one squeue for every job of this user, plus one sacct for
// those squeue no longer lists; never a call per job.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace chute::server {

struct CommandResult {
  int status = -1;  // exit status; -1: could not run or timed out
  std::string out, err;
  std::string error_text() const;  // err (or out) trimmed, for messages
};
// Runs argv (argv[0] looked up on PATH) with a deadline; stdin is /dev/null.
CommandResult run_command(const std::vector<std::string>& argv, double timeout_seconds = 30);
// Whether `name` is an executable file on PATH.
bool on_path(const std::string& name);

// One job as Slurm reports it.
struct SlurmJobRow {
  std::string id, name, state, reason;  // reason: why a PENDING job waits
};
// Slurm states in which the job may still run (it has not ended).
bool slurm_state_active(const std::string& state);

struct SlurmSnapshot {
  std::uint64_t generation = 0;  // 0: no poll yet
  std::chrono::steady_clock::time_point time;
  bool ok = false;    // squeue answered
  std::string error;  // when not
  std::map<std::string, SlurmJobRow> squeue;  // by Slurm job id
  std::map<std::string, SlurmJobRow> sacct;   // asked of sacct: ended, no longer in squeue
};

class SlurmCommands {
 public:
  // Throws std::runtime_error with a message naming the flag when sbatch
  // is not on PATH, Slurm does not answer, or the partition is unknown.
  static void check_setup(const std::string& partition);
  // The Slurm job id; throws SlurmError.
  static std::string sbatch(const std::vector<std::string>& args);
  static void scancel(const std::string& id);
  // Throws SlurmError when squeue fails (Slurm unreachable).
  static std::vector<SlurmJobRow> squeue_mine();
  // The ended jobs among `ids` that the accounting (or, without slurmdbd,
  // the job completion log) knows; empty when it cannot tell.
  static std::vector<SlurmJobRow> sacct(const std::vector<std::string>& ids);
};

struct SlurmError : std::runtime_error {
  // unreachable: the controller did not answer (try again later), as
  // against a refusal of the request.
  SlurmError(const std::string& what, bool no_answer) : std::runtime_error(what), unreachable(no_answer) {}
  bool unreachable;
};

// One thread asking Slurm about every tracked job at most every
// `interval`; readers wait for a snapshot newer than one they hold.
class SlurmPoller {
 public:
  explicit SlurmPoller(double interval_seconds);
  ~SlurmPoller();
  void start();
  void stop();
  // The jobs that squeue no longer lists are asked of sacct.
  void track(const std::string& slurm_id);
  void untrack(const std::string& slurm_id);
  SlurmSnapshot latest();
  // Waits (up to `wait`) for a snapshot taken after `after`.
  SlurmSnapshot newer_than(std::chrono::steady_clock::time_point after, std::chrono::milliseconds wait);

 private:
  void loop();
  std::chrono::duration<double> interval_;
  std::mutex mutex_;
  std::condition_variable changed_;
  bool stopping_ = false;
  std::multiset<std::string> tracked_;
  SlurmSnapshot snapshot_;
  std::thread thread_;
};

}  // namespace chute::server
