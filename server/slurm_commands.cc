#include "server/slurm_commands.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <sstream>

extern char** environ;

namespace chute::server {

namespace {

std::string trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  std::size_t i = 0;
  while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  return s.substr(i);
}

std::vector<std::string> split(const std::string& s, char sep, std::size_t max_fields) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (out.size() + 1 < max_fields) {
    const auto at = s.find(sep, start);
    if (at == std::string::npos) break;
    out.push_back(s.substr(start, at - start));
    start = at + 1;
  }
  out.push_back(s.substr(start));
  return out;
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (!trim(line).empty()) out.push_back(line);
  return out;
}

// Slurm's message when it cannot reach the controller (or its socket).
bool unreachable_text(const std::string& s) {
  return s.find("Unable to contact slurm controller") != std::string::npos ||
         s.find("Socket timed out") != std::string::npos || s.find("Connection refused") != std::string::npos ||
         s.find("Zero Bytes were transmitted") != std::string::npos;
}

}  // namespace

std::string CommandResult::error_text() const {
  std::string t = trim(err.empty() ? out : err);
  if (t.size() > 400) t = t.substr(0, 400) + "...";
  if (t.empty()) t = status < 0 ? "could not run or timed out" : "exit status " + std::to_string(status);
  return t;
}

bool on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string f = (dir.empty() ? "." : dir) + "/" + name;
    if (::access(f.c_str(), X_OK) == 0) return true;
  }
  return false;
}

CommandResult run_command(const std::vector<std::string>& argv, double timeout_seconds) {
  CommandResult r;
  int out_pipe[2], err_pipe[2];
  if (::pipe2(out_pipe, O_CLOEXEC) != 0) return r;
  if (::pipe2(err_pipe, O_CLOEXEC) != 0) {
    ::close(out_pipe[0]);
    ::close(out_pipe[1]);
    return r;
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, out_pipe[1], 1);
  posix_spawn_file_actions_adddup2(&fa, err_pipe[1], 2);
  // The daemon blocks these for sigwait; a child must not inherit that.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &fa, &attr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  if (rc != 0) {
    ::close(out_pipe[0]);
    ::close(err_pipe[0]);
    r.err = argv[0] + ": " + std::strerror(rc);
    return r;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_seconds);
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  int open_fds = 2;
  bool timed_out = false;
  while (open_fds > 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    if (::poll(fds, 2, static_cast<int>(left.count())) < 0 && errno != EINTR) break;
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[4096];
      const ssize_t n = ::read(fds[i].fd, buf, sizeof buf);
      if (n > 0) {
        (i == 0 ? r.out : r.err).append(buf, static_cast<std::size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        ::close(fds[i].fd);
        fds[i].fd = -1;
        --open_fds;
      }
    }
  }
  for (auto& f : fds)
    if (f.fd >= 0) ::close(f.fd);
  if (timed_out) ::kill(pid, SIGKILL);
  int wstatus = 0;
  while (::waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) {
    r.status = -1;
    r.err = argv[0] + ": no answer within " + std::to_string(static_cast<int>(timeout_seconds)) + " s";
  } else {
    r.status = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1;
  }
  return r;
}

bool slurm_state_active(const std::string& s) {
  static const char* const kActive[] = {"PENDING", "RUNNING", "CONFIGURING", "COMPLETING", "SUSPENDED",
                                        "REQUEUED", "REQUEUE_HOLD", "REQUEUE_FED", "RESIZING", "SIGNALING",
                                        "STAGE_OUT", "STOPPED", "RESV_DEL_HOLD", "SPECIAL_EXIT"};
  for (const char* a : kActive)
    if (s == a) return true;
  return false;
}

void SlurmCommands::check_setup(const std::string& partition) {
  for (const char* cmd : {"sbatch", "squeue", "scancel", "sinfo"})
    if (!on_path(cmd))
      throw std::runtime_error(std::string("--executor slurm: ") + cmd +
                               " is not on PATH (install Slurm's client commands, or put them on chuted's PATH)");
  const auto r = run_command({"sinfo", "--noheader", "--format=%R"}, 30);
  if (r.status != 0)
    throw std::runtime_error("--executor slurm: Slurm does not answer (sinfo: " + r.error_text() +
                             "); is slurmctld running, and SLURM_CONF right?");
  if (partition.empty()) return;
  std::string known;
  for (const auto& line : lines(r.out)) {
    if (trim(line) == partition) return;
    known += (known.empty() ? "" : ", ") + trim(line);
  }
  throw std::runtime_error("--slurm-partition " + partition + ": no such partition (Slurm has: " + known + ")");
}

std::string SlurmCommands::sbatch(const std::vector<std::string>& args) {
  std::vector<std::string> argv{"sbatch", "--parsable"};
  argv.insert(argv.end(), args.begin(), args.end());
  const auto r = run_command(argv, 60);
  if (r.status != 0) {
    const std::string text = r.error_text();
    throw SlurmError("sbatch: " + text, r.status < 0 || unreachable_text(text));
  }
  // --parsable: "ID" or "ID;CLUSTER"
  const std::string id = trim(split(trim(r.out), ';', 2)[0]);
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw SlurmError("sbatch: unexpected answer '" + trim(r.out) + "'", false);
  return id;
}

void SlurmCommands::scancel(const std::string& id) {
  const auto r = run_command({"scancel", id}, 30);
  if (r.status != 0) spdlog::warn("scancel {}: {}", id, r.error_text());
}

std::vector<SlurmJobRow> SlurmCommands::squeue_mine() {
  const auto r = run_command({"squeue", "--me", "--noheader", "--states=all", "--format=%i|%T|%r|%j"}, 30);
  if (r.status != 0) throw SlurmError("squeue: " + r.error_text(), true);
  std::vector<SlurmJobRow> rows;
  for (const auto& line : lines(r.out)) {
    const auto f = split(line, '|', 4);
    if (f.size() == 4) rows.push_back({trim(f[0]), f[3], trim(f[1]), trim(f[2])});
  }
  return rows;
}

std::vector<SlurmJobRow> SlurmCommands::sacct(const std::vector<std::string>& ids) {
  std::vector<SlurmJobRow> rows;
  if (ids.empty()) return rows;
  std::string list;
  for (const auto& id : ids) list += (list.empty() ? "" : ",") + id;
  // With slurmdbd the accounting; without it (plain sacct refuses) the
  // job completion log, which survives Slurm forgetting the job.
  auto r = run_command({"sacct", "--noheader", "--parsable2", "--allocations", "--format=JobID,JobName,State",
                        "--jobs=" + list},
                       30);
  if (r.status != 0)
    r = run_command({"sacct", "--completion", "--noheader", "--parsable2", "--format=JobID,JobName,State",
                     "--jobs=" + list},
                    30);
  if (r.status != 0) return rows;
  for (const auto& line : lines(r.out)) {
    const auto f = split(line, '|', 3);
    if (f.size() != 3) continue;
    // "CANCELLED by 0" -> CANCELLED; a job's later record wins.
    rows.push_back({trim(f[0]), f[1], split(trim(f[2]), ' ', 2)[0], ""});
  }
  return rows;
}

SlurmPoller::SlurmPoller(double interval_seconds) : interval_(interval_seconds) {}
SlurmPoller::~SlurmPoller() { stop(); }

void SlurmPoller::start() { thread_ = std::thread([this] { loop(); }); }

void SlurmPoller::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    changed_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
}

void SlurmPoller::track(const std::string& id) {
  std::lock_guard lock(mutex_);
  tracked_.insert(id);
}

void SlurmPoller::untrack(const std::string& id) {
  std::lock_guard lock(mutex_);
  if (auto it = tracked_.find(id); it != tracked_.end()) tracked_.erase(it);
}

SlurmSnapshot SlurmPoller::latest() {
  std::lock_guard lock(mutex_);
  return snapshot_;
}

SlurmSnapshot SlurmPoller::newer_than(std::chrono::steady_clock::time_point after, std::chrono::milliseconds wait) {
  std::unique_lock lock(mutex_);
  changed_.wait_for(lock, wait, [&] { return stopping_ || (snapshot_.generation > 0 && snapshot_.time > after); });
  return snapshot_;
}

void SlurmPoller::loop() {
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    std::vector<std::string> tracked(tracked_.begin(), tracked_.end());
    lock.unlock();
    SlurmSnapshot s;
    s.time = std::chrono::steady_clock::now();
    try {
      for (auto& row : SlurmCommands::squeue_mine()) s.squeue[row.id] = std::move(row);
      s.ok = true;
      std::vector<std::string> missing;
      for (const auto& id : tracked)
        if (!s.squeue.count(id) && (missing.empty() || missing.back() != id)) missing.push_back(id);
      for (auto& row : SlurmCommands::sacct(missing)) s.sacct[row.id] = std::move(row);
    } catch (const SlurmError& e) {
      s.error = e.what();
    }
    lock.lock();
    s.generation = snapshot_.generation + 1;
    if (!s.ok && snapshot_.ok) spdlog::warn("Slurm unreachable: {}", s.error);
    if (s.ok && !snapshot_.ok && snapshot_.generation > 0) spdlog::info("Slurm answers again");
    snapshot_ = std::move(s);
    changed_.notify_all();
    changed_.wait_for(lock, interval_, [this] { return stopping_; });
  }
}

}  // namespace chute::server
