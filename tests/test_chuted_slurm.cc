// chuted --executor slurm against a real Slurm: a private single-node
// cluster (tests/slurm/) per test, started and torn down by the test.
// Jobs run as Slurm batch jobs that exec `chuted --run-job` in the job's
// directory; the tests check what users see against local workers (same
// results to the bit, the same live events with no gap) and what happens
// when Slurm, its daemons or chuted fail.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

#include "tests/chuted_harness.h"
#include "tests/service_specs.h"
#include "tests/slurm/slurm_test.h"
#include "tests/subprocess.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every dataset of an HDF5 file, path -> its raw bytes.
std::map<std::string, std::string> datasets(const fs::path& file) {
  std::map<std::string, std::string> out;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return out;
  struct Ctx {
    hid_t file;
    std::map<std::string, std::string>* out;
  } ctx{f, &out};
  H5Ovisit(
      f, H5_INDEX_NAME, H5_ITER_NATIVE,
      [](hid_t, const char* name, const H5O_info_t* info, void* data) -> herr_t {
        if (info->type != H5O_TYPE_DATASET) return 0;
        auto* c = static_cast<Ctx*>(data);
        const hid_t d = H5Dopen2(c->file, name, H5P_DEFAULT);
        const hid_t t = H5Dget_type(d);
        const hid_t s = H5Dget_space(d);
        const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)) * H5Tget_size(t);
        std::string bytes(n, '\0');
        if (n > 0) H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
        (*c->out)[name] = bytes;
        H5Sclose(s);
        H5Tclose(t);
        H5Dclose(d);
        return 0;
      },
      &ctx);
  H5Fclose(f);
  return out;
}

v1::JobSpec seeded(v1::JobSpec spec, unsigned seed) {
  spec.mutable_geometry()->set_seed(seed);
  spec.set_name(spec.name() + "-" + std::to_string(seed));
  return spec;
}

// A job that runs several seconds and checkpoints often.
v1::JobSpec medium_spec(double sample_tau = 6.0) {
  auto spec = settled_spec();
  spec.set_name("medium");
  spec.mutable_run()->set_equilibrate_tau(0.5);
  spec.mutable_run()->set_sample_tau(sample_tau);
  spec.mutable_run()->set_checkpoint_interval_tau(0.5);
  return spec;
}

struct EventCheck {
  std::string problem;  // empty: numbered 1, 2, ... without a gap, one terminal state, last
  int submits = 0;      // "submitted to Slurm" lines
  int starts = 0;       // runs that began ("started on" or "resuming")
  v1::Job::State end = v1::Job::STATE_UNSPECIFIED;
  std::int64_t submit_ms = 0, first_run_ms = 0, last_run_ms = 0, end_ms = 0;
};

EventCheck check_events(const std::vector<v1::WatchJobResponse>& msgs) {
  EventCheck c;
  std::int64_t expect = 1;
  for (const auto& m : msgs) {
    if (!m.has_event()) continue;
    const auto& e = m.event();
    if (e.seq() != expect) c.problem += "seq " + std::to_string(e.seq()) + " where " + std::to_string(expect) + "; ";
    expect = e.seq() + 1;
    if (c.end != v1::Job::STATE_UNSPECIFIED) c.problem += "an event after the terminal one; ";
    if (e.has_state()) {
      const auto s = e.state().state();
      if (s == v1::Job::SUCCEEDED || s == v1::Job::FAILED || s == v1::Job::CANCELLED) {
        c.end = s;
        c.end_ms = e.time_unix_ms();
      }
    } else if (e.has_log() && e.log().text().rfind("submitted to Slurm", 0) == 0) {
      ++c.submits;
      if (!c.submit_ms) c.submit_ms = e.time_unix_ms();
    } else {
      if (e.has_log() && (e.log().text().rfind("started on", 0) == 0 || e.log().text().rfind("resuming", 0) == 0))
        ++c.starts;
      if (!c.first_run_ms) c.first_run_ms = e.time_unix_ms();
      c.last_run_ms = e.time_unix_ms();
    }
  }
  if (c.end == v1::Job::STATE_UNSPECIFIED) c.problem += "no terminal event; ";
  return c;
}

std::vector<v1::WatchJobResponse> watch_to_end(v1::ChuteService::Stub& stub, const std::string& id, double seconds) {
  return watch_all(stub, id, 0, seconds);
}

std::string slurm_id(const fs::path& data, const std::string& id) {
  std::string s;
  std::ifstream(data / "jobs" / id / "slurm-job") >> s;
  return s;
}

class SlurmTest : public SlurmClusterTest {};

// The core path: six jobs through Slurm on the 2-CPU node, each watched
// live from its first event to its last, the same as under local workers.
TEST_F(SlurmTest, SixJobsSucceedWatchedLiveAndMatchLocalWorkersToTheBit) {
  TempDir slurm_data, local_data;
  std::vector<v1::JobSpec> specs;
  for (unsigned seed = 1; seed <= 6; ++seed) specs.push_back(seeded(settled_spec(), seed));

  std::vector<std::string> slurm_ids;
  std::vector<EventCheck> checks(specs.size());
  {
    Chuted d(slurm_data.path(), kSlurmFlags);
    for (const auto& spec : specs) {
      v1::Job job;
      ASSERT_TRUE(submit(d.stub(), spec, &job).ok());
      slurm_ids.push_back(job.id());
    }
    std::vector<std::thread> watchers;
    for (std::size_t i = 0; i < specs.size(); ++i)
      watchers.emplace_back([&, i] { checks[i] = check_events(watch_to_end(d.stub(), slurm_ids[i], 240)); });
    for (auto& t : watchers) t.join();
    for (std::size_t i = 0; i < specs.size(); ++i) {
      SCOPED_TRACE(slurm_ids[i]);
      EXPECT_EQ(checks[i].problem, "");
      EXPECT_EQ(checks[i].end, v1::Job::SUCCEEDED) << get_job(d.stub(), slurm_ids[i]).reason();
      EXPECT_EQ(checks[i].submits, 1);
      EXPECT_EQ(checks[i].starts, 1);
      const auto f = fetch_results(d.stub(), slurm_ids[i]);
      EXPECT_TRUE(f.status.ok()) << f.status.error_message();
      EXPECT_TRUE(f.problems.empty());
      EXPECT_TRUE(f.data.count("results.h5"));
      const auto job = get_job(d.stub(), slurm_ids[i]);
      EXPECT_TRUE(job.live().has_progress());  // GetJob's live figures, as a local worker's
      EXPECT_GT(job.live().progress().step(), 0);
    }
    // Each ran once, as one Slurm job.
    const std::string comp = read_text(cluster_->conf().parent_path() / "jobcomp.txt");
    for (const auto& id : slurm_ids) {
      std::size_t n = 0;
      for (auto at = comp.find("Name=chute-" + id); at != std::string::npos; at = comp.find("Name=chute-" + id, at + 1))
        ++n;
      EXPECT_EQ(n, 1u) << id;
    }
  }
  std::vector<std::string> local_ids;
  {
    Chuted d(local_data.path(), {"--workers", "2"});
    for (const auto& spec : specs) {
      v1::Job job;
      ASSERT_TRUE(submit(d.stub(), spec, &job).ok());
      local_ids.push_back(job.id());
    }
    for (const auto& id : local_ids) ASSERT_EQ(wait_terminal(d.stub(), id, 240).state(), v1::Job::SUCCEEDED);
  }
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const auto a = datasets(slurm_data.path() / "jobs" / slurm_ids[i] / "results.h5");
    const auto b = datasets(local_data.path() / "jobs" / local_ids[i] / "results.h5");
    ASSERT_GT(a.size(), 5u);
    EXPECT_EQ(a.size(), b.size());
    for (const auto& [name, bytes] : a) EXPECT_TRUE(b.count(name) && b.at(name) == bytes) << name << " differs";
  }
  // The overhead of Slurm per job, for the record: the first figure
  // includes the wait for a free CPU (6 jobs, 2 CPUs), so its minimum is
  // the overhead proper.
  std::vector<double> to_first, to_end;
  for (const auto& c : checks) {
    to_first.push_back(static_cast<double>(c.first_run_ms - c.submit_ms) / 1e3);
    to_end.push_back(static_cast<double>(c.end_ms - c.last_run_ms) / 1e3);
  }
  std::sort(to_first.begin(), to_first.end());
  std::sort(to_end.begin(), to_end.end());
  std::printf("slurm overhead per job (%zu jobs): submit to first event min %.2f s, max %.2f s (waits for a CPU); "
              "last event to SUCCEEDED min %.3f s, max %.3f s\n",
              checks.size(), to_first.front(), to_first.back(), to_end.front(), to_end.back());
}

TEST_F(SlurmTest, ChuteCancelScancelsTheJobWhichCheckpointsAndEndsCancelled) {
  TempDir data;
  Chuted d(data.path(), kSlurmFlags);
  v1::Job job;
  ASSERT_TRUE(submit(d.stub(), medium_spec(200), &job).ok());
  const fs::path dir = data.path() / "jobs" / job.id();
  ASSERT_TRUE(eventually([&] { return get_job(d.stub(), job.id()).live().progress().step() > 0; }, 60));
  const std::string sid = slurm_id(data.path(), job.id());
  ASSERT_FALSE(sid.empty());
  v1::CancelJobRequest req;
  req.set_job_id(job.id());
  v1::Job after;
  auto ctx = deadline_context();
  ASSERT_TRUE(d.stub().CancelJob(ctx.get(), req, &after).ok());
  const auto end = wait_terminal(d.stub(), job.id(), 60);
  EXPECT_EQ(end.state(), v1::Job::CANCELLED) << end.reason();
  // The run stopped on its signal (not killed): it said so.
  EXPECT_EQ(read_text(dir / "run-outcome.txt").rfind("stopped", 0), 0u);
  EXPECT_NE(cluster_->client({"squeue", "--noheader", "--states=all", "--format=%T", "--jobs=" + sid}).find("CANCELLED"),
            std::string::npos);
  EXPECT_EQ(check_events(watch_all(d.stub(), job.id())).problem, "");
}

TEST_F(SlurmTest, ScancelFromOutsideChutedEndsTheJobCancelled) {
  TempDir data;
  Chuted d(data.path(), kSlurmFlags);
  v1::Job job;
  ASSERT_TRUE(submit(d.stub(), medium_spec(200), &job).ok());
  ASSERT_TRUE(eventually([&] { return get_job(d.stub(), job.id()).live().progress().step() > 0; }, 60));
  const std::string sid = slurm_id(data.path(), job.id());
  cluster_->client({"scancel", sid});
  const auto end = wait_terminal(d.stub(), job.id(), 60);
  EXPECT_EQ(end.state(), v1::Job::CANCELLED);
  EXPECT_NE(end.reason().find("scancel " + sid), std::string::npos) << end.reason();
}

// chuted killed with -9 while its jobs run in Slurm: the next chuted takes
// them over by their stored ids, submits none again, and every job ends
// SUCCEEDED with every event once, in order, and files that match.
TEST_F(SlurmTest, ChutedKilledMidRunReadoptsItsSlurmJobsAndSubmitsNoneTwice) {
  TempDir data;
  std::vector<std::string> ids;
  const int port = free_port();
  const auto flags = with(kSlurmFlags, {"--listen", "127.0.0.1:" + std::to_string(port)});
  {
    Chuted d(data.path(), flags);
    for (unsigned seed = 1; seed <= 3; ++seed) {
      v1::Job job;
      ASSERT_TRUE(submit(d.stub(), seeded(medium_spec(20), seed), &job).ok());
      ids.push_back(job.id());
    }
    // Two run (2 CPUs, about 5 s each), one waits in Slurm's queue.
    ASSERT_TRUE(eventually([&] { return get_job(d.stub(), ids[0]).live().progress().step() > 0; }, 60));
    d.kill9();
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));
  Chuted d(data.path(), flags);
  for (const auto& id : ids) {
    SCOPED_TRACE(id);
    const auto c = check_events(watch_all(d.stub(), id, 0, 240));
    EXPECT_EQ(c.problem, "");
    EXPECT_EQ(c.end, v1::Job::SUCCEEDED) << get_job(d.stub(), id).reason();
    EXPECT_EQ(c.submits, 1);
    EXPECT_EQ(c.starts, 1);  // the run's first events were not republished again
    const auto f = fetch_results(d.stub(), id);
    EXPECT_TRUE(f.status.ok());
    EXPECT_TRUE(f.problems.empty());
  }
  const std::string comp = read_text(cluster_->conf().parent_path() / "jobcomp.txt");
  for (const auto& id : ids) {
    std::size_t n = 0;
    for (auto at = comp.find("Name=chute-" + id); at != std::string::npos; at = comp.find("Name=chute-" + id, at + 1)) ++n;
    EXPECT_EQ(n, 1u) << id << " ran in Slurm " << n << " times";
  }
}

// Fair turns stay chuted's: with --slurm-max-jobs 1 one job at a time is
// in Slurm (the others wait in chuted's queue, where owners take turns),
// though the node has room for two.
TEST_F(SlurmTest, SlurmMaxJobsBoundsTheJobsInSlurmAtOnce) {
  TempDir data;
  Chuted d(data.path(), with(kSlurmFlags, {"--slurm-max-jobs", "1"}));
  std::vector<std::string> ids;
  for (const char* owner : {"ann", "bob", "ann"}) {
    v1::Job job;
    ASSERT_TRUE(submit_as(d.stub(), medium_spec(), owner, &job).ok());
    ids.push_back(job.id());
  }
  std::size_t most = 0;
  std::vector<std::string> order;  // chute ids in the order Slurm got them
  while (std::any_of(ids.begin(), ids.end(), [&](const std::string& id) {
    const auto s = get_job(d.stub(), id).state();
    return s == v1::Job::QUEUED || s == v1::Job::RUNNING;
  })) {
    std::size_t in_slurm = 0;
    for (const auto& line : lines_of(cluster_->client({"squeue", "--noheader", "--format=%j"}))) {
      ++in_slurm;
      if (std::find(order.begin(), order.end(), line) == order.end()) order.push_back(line);
    }
    most = std::max(most, in_slurm);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  for (const auto& id : ids) EXPECT_EQ(get_job(d.stub(), id).state(), v1::Job::SUCCEEDED);
  EXPECT_EQ(most, 1u);
  // ann, then bob (turns), then ann's second.
  ASSERT_EQ(order.size(), 3u);
  EXPECT_EQ(order[0], "chute-" + ids[0]);
  EXPECT_EQ(order[1], "chute-" + ids[1]);
  EXPECT_EQ(order[2], "chute-" + ids[2]);
}

// SIGTERM: chuted stops, its Slurm jobs run on; the next chuted re-adopts
// them and they end SUCCEEDED, submitted once.
TEST_F(SlurmTest, ChutedStoppedWithSigtermLeavesItsJobsRunningInSlurm) {
  TempDir data;
  const auto flags = with(kSlurmFlags, {"--listen", "127.0.0.1:" + std::to_string(free_port())});
  std::string id, sid;
  {
    Chuted d(data.path(), flags);
    v1::Job job;
    // Long enough (about 15 s here) that it is still running when the
    // stopped chuted is gone and squeue is asked (20 tau raced that).
    ASSERT_TRUE(submit(d.stub(), medium_spec(100), &job).ok());
    id = job.id();
    ASSERT_TRUE(eventually([&] { return get_job(d.stub(), id).live().progress().step() > 0; }, 60));
    sid = slurm_id(data.path(), id);
    EXPECT_EQ(d.terminate(60).exit_status, 0);
  }
  EXPECT_NE(cluster_->client({"squeue", "--noheader", "--format=%T", "--jobs=" + sid}).find("RUNNING"),
            std::string::npos);
  Chuted d(data.path(), flags);
  const auto c = check_events(watch_all(d.stub(), id, 0, 240));
  EXPECT_EQ(c.problem, "");
  EXPECT_EQ(c.end, v1::Job::SUCCEEDED) << get_job(d.stub(), id).reason();
  EXPECT_EQ(c.submits, 1);
  EXPECT_EQ(c.starts, 1);
}

// slurmd killed mid-job and restarted: the job runs on (Slurm keeps it
// while slurmd is back within SlurmdTimeout) or is submitted again; it
// ends SUCCEEDED, never with two runs at once.
TEST_F(SlurmTest, SlurmdKilledAndRestartedMidJobTheJobStillSucceeds) {
  TempDir data;
  Chuted d(data.path(), kSlurmFlags);
  v1::Job job;
  ASSERT_TRUE(submit(d.stub(), medium_spec(), &job).ok());
  ASSERT_TRUE(eventually([&] { return get_job(d.stub(), job.id()).live().progress().step() > 0; }, 60));
  cluster_->control("kill-slurmd");
  std::this_thread::sleep_for(std::chrono::seconds(2));
  cluster_->control("start-slurmd");
  const auto c = check_events(watch_all(d.stub(), job.id(), 0, 240));
  EXPECT_EQ(c.problem, "");
  EXPECT_EQ(c.end, v1::Job::SUCCEEDED) << get_job(d.stub(), job.id()).reason();
  EXPECT_TRUE(fetch_results(d.stub(), job.id()).problems.empty());
}

// slurmctld killed with -9 and restarted 2 s later: Slurm may lose the
// job, start it again, or reuse its id; chuted ends it SUCCEEDED anyway,
// with its events in order and no two runs at once (the job's lock).
TEST_F(SlurmTest, SlurmctldKilledAndRestartedEveryJobStillSucceeds) {
  TempDir data;
  Chuted d(data.path(), kSlurmFlags);
  std::vector<std::string> ids;
  for (unsigned seed = 1; seed <= 3; ++seed) {
    v1::Job job;
    ASSERT_TRUE(submit(d.stub(), seeded(medium_spec(), seed), &job).ok());
    ids.push_back(job.id());
  }
  ASSERT_TRUE(eventually([&] { return get_job(d.stub(), ids[0]).live().progress().step() > 0; }, 60));
  cluster_->control("kill-ctld");
  std::this_thread::sleep_for(std::chrono::seconds(2));
  cluster_->control("start-ctld");
  // A job that Slurm starts again on top of its first run leaves the node
  // DRAIN ("Duplicate jobid"); an admin resumes it, as here.
  std::this_thread::sleep_for(std::chrono::seconds(6));
  cluster_->control("resume-node");
  for (const auto& id : ids) {
    SCOPED_TRACE(id);
    const auto c = check_events(watch_all(d.stub(), id, 0, 240));
    EXPECT_EQ(c.problem, "");
    EXPECT_EQ(c.end, v1::Job::SUCCEEDED) << get_job(d.stub(), id).reason();
    EXPECT_TRUE(fetch_results(d.stub(), id).problems.empty());
  }
}

// Killed by Slurm at its time limit (--time=1 through --slurm-extra, which
// comes after chuted's own --time): the run checkpoints on Slurm's SIGTERM,
// chuted submits it again and it resumes from the checkpoint.
TEST_F(SlurmTest, AJobKilledAtItsTimeLimitIsSubmittedAgainAndResumesFromItsCheckpoint) {
  TempDir data;
  Chuted d(data.path(), with(kSlurmFlags, {"--slurm-extra", "--time=1"}));
  v1::Job job;
  ASSERT_TRUE(submit(d.stub(), medium_spec(5000), &job).ok());
  const fs::path events = data.path() / "jobs" / job.id() / "events.jsonl";
  // Slurm enforces limits every 30 s: the kill comes 60 to 90 s in.
  ASSERT_TRUE(eventually([&] { return read_text(events).find("resuming from checkpoint.h5") != std::string::npos; },
                         150))
      << read_text(events);
  const std::string text = read_text(events);
  EXPECT_NE(text.find("ended TIMEOUT before the run finished; submitting it again"), std::string::npos);
  EXPECT_EQ(get_job(d.stub(), job.id()).state(), v1::Job::RUNNING);
  v1::CancelJobRequest req;
  req.set_job_id(job.id());
  v1::Job after;
  auto ctx = deadline_context();
  ASSERT_TRUE(d.stub().CancelJob(ctx.get(), req, &after).ok());
  EXPECT_EQ(wait_terminal(d.stub(), job.id(), 60).state(), v1::Job::CANCELLED);
  const auto c = check_events(watch_all(d.stub(), job.id()));
  EXPECT_EQ(c.problem, "");
  EXPECT_EQ(c.submits, 2);
  EXPECT_EQ(c.starts, 2);
}

ProcessResult start_chuted(const fs::path& data, const std::vector<std::string>& flags, double seconds = 30) {
  std::vector<std::string> argv{CHUTED_BIN, "--listen", "127.0.0.1:0", "--data-dir", data.string(),
                                "--insecure-no-auth"};
  argv.insert(argv.end(), flags.begin(), flags.end());
  return run_process(argv, seconds);
}

TEST_F(SlurmTest, BadConfigurationIsAClearErrorAtStart) {
  TempDir data;
  {
    const auto r = start_chuted(data.path(), {"--executor", "slurm", "--slurm-partition", "nosuch"});
    EXPECT_EQ(r.exit_status, 1);
    EXPECT_NE(r.err.find("--slurm-partition nosuch: no such partition (Slurm has: debug)"), std::string::npos) << r.err;
  }
  {
    const auto r = start_chuted(data.path(), {"--executor", "slurn"});
    EXPECT_EQ(r.exit_status, 2);
    EXPECT_NE(r.err.find("--executor slurn: expected local or slurm"), std::string::npos) << r.err;
  }
  {
    const auto r = run_process({"/usr/bin/env", "PATH=/nonexistent", CHUTED_BIN, "--listen", "127.0.0.1:0",
                                "--data-dir", data.path().string(), "--insecure-no-auth", "--executor", "slurm"},
                               30);
    EXPECT_EQ(r.exit_status, 1);
    EXPECT_NE(r.err.find("sbatch is not on PATH"), std::string::npos) << r.err;
  }
  for (const auto& [flag, value, message] :
       std::vector<std::tuple<std::string, std::string, std::string>>{
           {"--slurm-max-jobs", "0", "--slurm-max-jobs 0: expected an integer >= 1"},
           {"--slurm-poll-interval", "0", "--slurm-poll-interval 0: expected a positive number"},
           {"--slurm-rate", "-1", "--slurm-rate -1: expected a positive number"},
           {"--slurm-unreachable-minutes", "x", "--slurm-unreachable-minutes x: expected a positive number"}}) {
    const auto r = start_chuted(data.path(), {"--executor", "slurm", flag, value});
    EXPECT_EQ(r.exit_status, 2) << flag;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
  }
  cluster_->control("kill-ctld");
  {
    const auto t0 = Clock::now();
    const auto r = start_chuted(data.path(), {"--executor", "slurm"}, 60);
    EXPECT_EQ(r.exit_status, 1);
    EXPECT_NE(r.err.find("Slurm does not answer"), std::string::npos) << r.err;
    EXPECT_LT(Clock::now() - t0, std::chrono::seconds(45));
  }
}

// Slurm down mid-run: a job waiting in Slurm's queue (held back by
// --begin) and one waiting to be submitted both fail with the reason after
// --slurm-unreachable-minutes; neither hangs.
TEST_F(SlurmTest, SlurmDownMidRunFailsTheJobsNotRunningWithTheReason) {
  TempDir data;
  // From a flags file, where --slurm-extra takes the rest of its line.
  const fs::path flags_file = data.path() / "chuted.flags";
  std::ofstream(flags_file) << "--slurm-unreachable-minutes 0.1\n--slurm-extra --begin=now+3600 --nice=10  # held back\n";
  Chuted d(data.path() / "data", with(kSlurmFlags, {"--config", flags_file.string()}));
  v1::Job pending, waiting;
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &pending).ok());
  ASSERT_TRUE(eventually([&] { return !slurm_id(data.path() / "data", pending.id()).empty(); }, 30));
  cluster_->control("kill-ctld");
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &waiting).ok());
  const auto p = wait_terminal(d.stub(), pending.id(), 90);
  EXPECT_EQ(p.state(), v1::Job::FAILED);
  EXPECT_NE(p.reason().find("Slurm unreachable for 0.1 minute(s) (--slurm-unreachable-minutes) and the job not running"),
            std::string::npos)
      << p.reason();
  const auto w = wait_terminal(d.stub(), waiting.id(), 90);
  EXPECT_EQ(w.state(), v1::Job::FAILED);
  EXPECT_NE(w.reason().find("Slurm unreachable for 0.1 minute(s) (--slurm-unreachable-minutes)"), std::string::npos)
      << w.reason();
  EXPECT_NE(w.reason().find("Unable to contact slurm controller"), std::string::npos) << w.reason();
}

// Two copies of one job can never run at once: the second finds the job's
// lock held and leaves without touching its directory.
TEST(RunJobLock, ASecondCopyOfARunningJobRefusesAndTouchesNothing) {
  TempDir data;
  const fs::path dir = data.path() / "jabc";
  fs::create_directories(dir);
  {
    Chuted d(data.path() / "daemon");  // only to build the spec's JSON as chuted stores it
    v1::Job job;
    ASSERT_TRUE(submit(d.stub(), medium_spec(200), &job).ok());
    ASSERT_TRUE(eventually([&] { return fs::exists(data.path() / "daemon" / "jobs" / job.id() / "spec.json"); }, 30));
    fs::copy_file(data.path() / "daemon" / "jobs" / job.id() / "spec.json", dir / "spec.json");
  }
  ChildProcess first({CHUTED_BIN, "--run-job", dir.string(), "--progress-interval", "0.2"});
  ASSERT_TRUE(eventually([&] { return read_text(dir / "run-events.jsonl").find("progress") != std::string::npos; }, 60));
  const auto snapshot = [&] {
    std::map<std::string, std::uintmax_t> sizes;
    for (const auto& e : fs::directory_iterator(dir)) sizes[e.path().filename()] = 0;
    return sizes;
  };
  const auto files_before = snapshot();
  first.send_signal(SIGSTOP);  // frozen: nothing it writes can move the files now
  const auto events_before = read_text(dir / "run-events.jsonl");
  const auto second = run_process({CHUTED_BIN, "--run-job", dir.string()}, 30);
  EXPECT_EQ(second.exit_status, 75);
  EXPECT_NE(second.err.find("is being run by another process"), std::string::npos) << second.err;
  EXPECT_TRUE(read_text(dir / "run-events.jsonl") == events_before) << "the second copy wrote run-events.jsonl";
  EXPECT_EQ(snapshot(), files_before);
  EXPECT_FALSE(fs::exists(dir / "run-outcome.txt"));
  first.send_signal(SIGCONT);
  first.send_signal(SIGTERM);
  const auto r = first.wait(60);
  EXPECT_EQ(r.exit_status, 3);  // stopped on the signal, checkpointed
  EXPECT_TRUE(fs::exists(dir / "checkpoint.h5"));
  EXPECT_EQ(read_text(dir / "run-outcome.txt").rfind("stopped", 0), 0u);
}

}  // namespace
}  // namespace chute
