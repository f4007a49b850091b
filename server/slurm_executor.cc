#include "jobs/atomic_file.h"
#include "server/slurm_executor.h"

#include <google/protobuf/util/message_differencer.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "server/event_file.h"
#include "jobs/job_cost.h"
#include "jobs/job_memory.h"
#include "jobs/run_in_dir.h"
#include "server/job_dir_lock.h"

namespace chute::server {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {


std::string read_word(const fs::path& path) {
  std::ifstream in(path);
  std::string w;
  in >> w;
  return w;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string job_name(const std::string& id) { return "chute-" + id; }

// An event as the run wrote it, without what the hub sets.
v1::JobEvent content(v1::JobEvent e) {
  e.clear_seq();
  e.clear_time_unix_ms();
  return e;
}

std::string fmt(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

// What the job waits for, while Slurm has it waiting to run (the job's
// reason as squeue gives it: Resources, Priority, BeginTime, ...); empty
// when it is not waiting.
std::string waiting_text(const SlurmJobRow& row) {
  const std::string job = " (job " + row.id + ")";
  if (row.state == "PENDING" || row.state.rfind("REQUEUE", 0) == 0) {
    if (row.reason.empty() || row.reason == "None" || row.reason == "(null)") return "waiting in Slurm" + job;
    return "waiting in Slurm: " + row.reason + job;
  }
  if (row.state == "CONFIGURING") return "waiting in Slurm: its node is being configured" + job;
  return "";
}

}  // namespace

SlurmExecutor::SlurmExecutor(const Options& options, EventHub& hub, JobStore& store)
    : options_(options), hub_(hub), store_(store), poller_(options.slurm_poll_seconds) {
  SlurmCommands::check_setup(options.slurm_partition);
  std::error_code ec;
  chuted_path_ = fs::read_symlink("/proc/self/exe", ec).string();
  if (ec) throw std::runtime_error("--executor slurm: cannot find chuted's own path: " + ec.message());
  poller_.start();
  spdlog::info("executor: Slurm (partition {}, at most {} job(s) in Slurm, polled every {} s)",
               options.slurm_partition.empty() ? "default" : options.slurm_partition, options.slurm_max_jobs,
               options.slurm_poll_seconds);
}

SlurmExecutor::~SlurmExecutor() { poller_.stop(); }

std::vector<std::string> SlurmExecutor::sbatch_args(const ExecutorJob& job, int time_factor) const {
  const RunConfig config = job.config ? *job.config : job::stored_job(job.spec_json, job.dir).config;
  const auto cost = job::job_cost(config);
  const int threads = options_.threads_per_job;
  // The same estimate the intake admits the job by (--max-job-memory-mb),
  // so that Slurm grants what chuted assumed.
  const auto mem_mb = static_cast<long long>(std::ceil(job::job_memory(config).bytes / (1024.0 * 1024.0)));
  // Twice the estimate at --slurm-rate, plus ten minutes for the start,
  // the checkpoints and the results file; doubled after each time-out.
  const double seconds = cost.particle_steps / (options_.slurm_rate * threads);
  const auto minutes = static_cast<long long>(std::ceil((2.0 * seconds / 60.0 + 10.0) * time_factor));
  std::vector<std::string> a{
      "--job-name=" + job_name(job.id),
      "--comment=chuted:" + job.id + ":" + job.owner,
      "--ntasks=1",
      "--cpus-per-task=" + std::to_string(threads),
      "--mem=" + std::to_string(mem_mb) + "M",
      "--time=" + std::to_string(minutes),
      "--requeue",
      "--open-mode=append",
      "--output=" + (job.dir / "slurm-%j.out").string(),
      "--chdir=" + job.dir.string(),
  };
  if (!options_.slurm_partition.empty()) a.push_back("--partition=" + options_.slurm_partition);
  if (!options_.slurm_account.empty()) a.push_back("--account=" + options_.slurm_account);
  if (!options_.slurm_qos.empty()) a.push_back("--qos=" + options_.slurm_qos);
  std::istringstream extra(options_.slurm_extra);
  for (std::string w; extra >> w;) a.push_back(w);
  a.push_back((job.dir / job::kSlurmScriptFile).string());
  return a;
}

JobOutcome SlurmExecutor::run(const ExecutorJob& job, const std::atomic<bool>& stop) {
  try {
    return follow(job, stop);
  } catch (const std::exception& e) {
    JobOutcome out;
    out.failed = true;
    out.reason = e.what();
    return out;
  }
}

JobOutcome SlurmExecutor::follow(const ExecutorJob& job, const std::atomic<bool>& stop) {
  const std::string& id = job.id;
  const fs::path& dir = job.dir;
  fs::create_directories(dir);
  if (!fs::exists(dir / job::kSpecFile)) job::write_file_atomically(dir / job::kSpecFile, job.spec_json);
  const auto log = [&](const std::string& level, const std::string& text) {
    hub_.append_log(id, level, text);
    if (level == "warn") spdlog::warn("job={} user={} {}", id, job.owner, text);
    else spdlog::info("job={} user={} {}", id, job.owner, text);
  };

  std::string sid = read_word(dir / job::kSlurmJobIdFile);
  // The job is QUEUED (held by this worker) while it waits in Slurm and
  // RUNNING once its run has begun: Slurm says RUNNING, or the run's first
  // events arrive. Told to the scheduler on each change only.
  bool started = job.running;
  Clock::time_point started_at{};  // when this executor saw it begin; {}: before it took the job
  std::string told_waiting;
  const auto mark_started = [&] {
    if (started) return;
    started = true;
    started_at = Clock::now();
    told_waiting.clear();
    if (job.started) job.started("running (Slurm job " + sid + ")");
  };
  const auto mark_waiting = [&](const std::string& why) {
    if (!started && told_waiting == why) return;
    started = false;
    told_waiting = why;
    if (job.waiting) job.waiting(why);
  };

  // The run's events, republished; the live statistics rebuilt from them
  // as a local worker keeps them.
  EventFileReader reader(dir);
  reader.load_cursor();
  v1::LiveStats live;
  Clock::time_point last_live{};
  bool skip_checked = false;
  const auto publish = [&](bool final_batch) {
    auto events = reader.read_new();
    std::size_t skip = 0;
    if (!skip_checked) {
      // A daemon killed between republishing a batch and saving the cursor
      // has the batch's head in its hub already.
      skip_checked = true;
      const std::int64_t last = hub_.last_seq(id);
      const auto tail = hub_.read(id, std::max<std::int64_t>(0, last - 64), std::chrono::milliseconds(0)).events;
      for (std::size_t j = std::min(events.size(), tail.size()); j > 0 && skip == 0; --j) {
        bool same = true;
        for (std::size_t k = 0; k < j && same; ++k)
          same = google::protobuf::util::MessageDifferencer::Equals(content(events[k]),
                                                                     content(tail[tail.size() - j + k]));
        if (same) skip = j;
      }
    }
    // Its events show that it runs (before they are republished, so that
    // RUNNING comes first).
    if (!events.empty()) mark_started();
    for (std::size_t k = 0; k < events.size(); ++k) {
      auto& e = events[k];
      if (e.has_progress()) *live.mutable_progress() = e.progress();
      if (e.has_histogram()) *live.mutable_histogram() = e.histogram();
      if (e.has_omega()) *live.mutable_omega() = e.omega();
      if (k >= skip) hub_.append(id, std::move(e));
    }
    if (!events.empty()) reader.save_cursor();
    if ((!events.empty() && Clock::now() - last_live >= std::chrono::seconds(1)) || final_batch) {
      last_live = Clock::now();
      store_.set_live(id, live);
    }
  };

  const auto record = [&](const std::string& s) {
    sid = s;
    if (s.empty()) {
      std::error_code ignored;
      fs::remove(dir / job::kSlurmJobIdFile, ignored);
    } else {
      job::write_file_atomically(dir / job::kSlurmJobIdFile, s + "\n");
      poller_.track(s);
    }
  };
  const auto matches = [&](const SlurmJobRow& row) { return row.name == job_name(id); };
  if (job.adopting) {
    // The id stored, or, when the daemon died between sbatch and storing
    // it, the job of this name: one poll tells.
    const auto snap = poller_.newer_than(Clock::now(), std::chrono::milliseconds(static_cast<int>(
                                                           3000 * options_.slurm_poll_seconds + 30000)));
    if (sid.empty())
      for (const auto& [sid_found, row] : snap.squeue)
        if (matches(row) && slurm_state_active(row.state)) {
          record(sid_found);
          log("info", "re-adopted Slurm job " + sid_found + " (found by its name)");
        }
    if (!sid.empty()) {
      poller_.track(sid);
      log("info", "re-adopted Slurm job " + sid);
    }
  }
  bool cancel_sent = false;
  int submits = 0, time_factor = 1, unknown_polls = 0;
  std::uint64_t seen_generation = 0;
  Clock::time_point unreachable_since{};  // when Slurm stopped answering sbatch; {}: it answers
  Clock::time_point submitted_at{};
  bool told_unreachable = false, told_locked = false;
  std::string last_end;
  JobOutcome out;
  // `ran`: the outcome is the run's own (it wrote it), so the run began.
  const auto finish = [&](const RunOutcome& o, bool ran = false) {
    publish(true);
    if (ran) mark_started();
    if (!sid.empty()) {
      // A copy Slurm still holds (requeued after a controller restart)
      // must not run again: the job is over.
      const auto snap = poller_.latest();
      if (const auto it = snap.squeue.find(sid);
          it != snap.squeue.end() && matches(it->second) && slurm_state_active(it->second.state))
        SlurmCommands::scancel(sid);
      poller_.untrack(sid);
    }
    out.failed = o.kind == "failed";
    out.stopped = o.kind == "stopped";
    out.reason = o.reason.empty() ? o.kind : o.reason;
    return out;
  };

  for (;;) {
    publish(false);
    const bool cancelling = (stop || job.adopting) && store_.cancel_requested(id);
    if (stop && !cancelling) {
      // The daemon drains: the job runs on in Slurm.
      publish(true);
      if (!sid.empty()) poller_.untrack(sid);
      out.detached = true;
      return out;
    }
    if (cancelling && !cancel_sent && !sid.empty()) {
      SlurmCommands::scancel(sid);
      cancel_sent = true;
      log("info", "cancel: scancel " + sid + " (the run checkpoints and stops)");
    }
    if (sid.empty()) {
      if (cancelling) return finish({"stopped", "cancelled"});
      // It ended while no Slurm id was stored (the daemon died between
      // that end and a resubmission): nothing to submit.
      if (const auto o = read_run_outcome(dir); (o.kind == "finished" || o.kind == "failed") && !job_dir_locked(dir))
        return finish(o, true);
      if (submits >= kMaxSubmits)
        return finish({"failed", "ran " + std::to_string(submits) + " times in Slurm without finishing (last: " +
                                     last_end + ")"});
      const auto args = sbatch_args(job, time_factor);
      std::string script = "#!/bin/sh\n# chuted job " + id +
                           ", written by chuted: runs the job in this directory (chuted --run-job).\nexec " +
                           shell_quote(chuted_path_) + " --run-job " + shell_quote(dir.string()) +
                           " --threads-per-job " + std::to_string(options_.threads_per_job) +
                           " --progress-interval " + fmt(options_.progress_interval_seconds) +
                           " --histogram-interval " + fmt(options_.histogram_interval_seconds) +
                           " --checkpoint-interval-tau " + fmt(options_.checkpoint_interval_tau) +
                           " --checkpoint-wall-minutes " + fmt(options_.checkpoint_wall_minutes) + "\n";
      job::write_file_atomically(dir / job::kSlurmScriptFile, script);
      fs::permissions(dir / job::kSlurmScriptFile, fs::perms::owner_all, fs::perm_options::add);
      std::error_code ignored;
      fs::remove(dir / job::kRunOutcomeFile, ignored);
      try {
        const std::string s = SlurmCommands::sbatch(args);
        record(s);
      } catch (const SlurmError& e) {
        if (!e.unreachable) return finish({"failed", std::string("Slurm refused the job: ") + e.what()});
        if (unreachable_since == Clock::time_point{}) unreachable_since = Clock::now();
        if (Clock::now() - unreachable_since > std::chrono::duration<double>(60 * options_.slurm_unreachable_minutes))
          return finish({"failed", "Slurm unreachable for " + fmt(options_.slurm_unreachable_minutes) +
                                       " minute(s) (--slurm-unreachable-minutes): " + e.what()});
        if (!told_unreachable) log("warn", std::string("waiting for Slurm to submit the job: ") + e.what());
        told_unreachable = true;
        poller_.newer_than(Clock::now(), std::chrono::milliseconds(static_cast<int>(1000 * options_.slurm_poll_seconds)));
        continue;
      }
      ++submits;
      submitted_at = Clock::now();
      unknown_polls = 0;
      unreachable_since = {};
      told_unreachable = told_locked = false;
      log("info", "submitted to Slurm as job " + sid);
      mark_waiting("waiting in Slurm (job " + sid + ")");
      continue;
    }
    // A run that ended by itself says so in its outcome file, and its lock
    // is free: no need to wait for Slurm to notice.
    {
      const auto o = read_run_outcome(dir);
      if ((o.kind == "finished" || o.kind == "failed") && !job_dir_locked(dir)) return finish(o, true);
    }
    const auto snap = poller_.newer_than(Clock::now() - std::chrono::hours(1), std::chrono::milliseconds(250));
    if (snap.generation == seen_generation) {
      poller_.newer_than(Clock::now(), std::chrono::milliseconds(250));  // the follow interval
      continue;
    }
    seen_generation = snap.generation;
    if (!snap.ok) {
      // Slurm down for good must not hold the job for ever: once the limit
      // has passed and no run holds the job's lock (none is running), it
      // fails with the reason.
      if (unreachable_since == Clock::time_point{}) unreachable_since = Clock::now();
      if (Clock::now() - unreachable_since > std::chrono::duration<double>(60 * options_.slurm_unreachable_minutes) &&
          !job_dir_locked(dir) && read_run_outcome(dir).kind != "finished")
        return finish({"failed", "Slurm unreachable for " + fmt(options_.slurm_unreachable_minutes) +
                                     " minute(s) (--slurm-unreachable-minutes) and the job not running: " + snap.error});
      if (!told_unreachable)
        log("warn", "Slurm unreachable (" + snap.error + "); the job's events still flow, its state is read again "
                    "when Slurm answers");
      told_unreachable = true;
      continue;
    }
    if (told_unreachable) log("info", "Slurm answers again");
    told_unreachable = false;
    unreachable_since = {};
    // Where Slurm has the job.
    std::string ended;  // its end state; empty: it may still run
    if (const auto it = snap.squeue.find(sid); it != snap.squeue.end()) {
      if (!matches(it->second)) {
        ended = "LOST (Slurm gave its id to another job)";
      } else if (!slurm_state_active(it->second.state)) {
        ended = it->second.state;
      } else if (it->second.state == "PENDING" && it->second.reason.rfind("launch failed requeued held", 0) == 0) {
        // Slurm holds a job whose launch failed (after a controller
        // restart, a node that had it running already): it would wait for
        // an admin. Its run, if any, has ended (the lock tells below).
        SlurmCommands::scancel(sid);
        ended = "held by Slurm (launch failed requeued held), cancelled";
      } else if (it->second.state == "RUNNING") {
        mark_started();  // on its node
      } else if (const auto why = waiting_text(it->second); !why.empty() &&
                 (!started || (snap.time > started_at && !job_dir_locked(dir)))) {
        // Not begun, or back in Slurm's queue (requeued by Slurm) with no
        // run holding its lock; a poll from before the run was seen to
        // begin tells nothing.
        mark_waiting(why);
      }
      unknown_polls = 0;
    } else if (const auto at = snap.sacct.find(sid); at != snap.sacct.end() && matches(at->second) &&
                                                   !slurm_state_active(at->second.state)) {
      ended = at->second.state;
    } else if (snap.time > submitted_at + std::chrono::seconds(1) && ++unknown_polls >= 3) {
      // Never at the first miss: a controller just restarted may not list
      // it yet.
      ended = "LOST (unknown to Slurm)";
    }
    if (ended.empty()) continue;
    if (job_dir_locked(dir)) {
      // Slurm lost track of it, but its process runs on: wait for it.
      if (!told_locked)
        log("warn", "Slurm job " + sid + " is " + ended + " to Slurm but its run still holds the job's lock");
      told_locked = true;
      continue;
    }
    publish(false);
    const auto o = read_run_outcome(dir);
    if (o.kind == "finished" || o.kind == "failed") return finish(o, true);
    poller_.untrack(sid);
    const std::string old = sid;
    record("");
    if (cancelling) return finish({"stopped", "cancelled"});
    if (ended == "CANCELLED") {
      publish(true);
      out.cancelled = true;
      out.reason = "cancelled in Slurm (scancel " + old + " from outside chuted)";
      return out;
    }
    if (ended == "TIMEOUT") time_factor *= 2;
    last_end = "Slurm job " + old + " " + ended;
    log("warn", "Slurm job " + old + " ended " + ended +
                    " before the run finished; submitting it again, it continues from its last checkpoint");
  }
}

}  // namespace chute::server
