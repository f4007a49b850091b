// chuted --executor slurm with a job that Slurm holds PENDING (the node
// taken by another user's job): the job is QUEUED with Slurm's reason, not
// RUNNING, in GetJob, `chute status` and the job's events, and becomes
// RUNNING only when its run begins; a chuted killed meanwhile re-adopts it
// still waiting. On the private single-node cluster of tests/slurm/.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "tests/chuted_harness.h"
#include "tests/service_specs.h"
#include "tests/slurm/slurm_test.h"
#include "tests/subprocess.h"
#include "tests/temp_dir.h"
#include "tests/test_files.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

// What the job's events say, in order: "STATE: reason" for a state event,
// "log: text" for a log line, "run" for any other (the run's progress).
std::vector<std::string> event_lines(v1::ChuteService::Stub& stub, const std::string& id, double seconds) {
  std::vector<std::string> out;
  for (const auto& m : watch_all(stub, id, 0, seconds)) {
    if (!m.has_event()) continue;
    const auto& e = m.event();
    if (e.has_state())
      out.push_back(v1::Job::State_Name(e.state().state()) + ": " + e.state().reason());
    else if (e.has_log())
      out.push_back("log: " + e.log().text());
    else
      out.push_back("run");
  }
  return out;
}

std::size_t index_of(const std::vector<std::string>& lines, const std::string& prefix) {
  for (std::size_t i = 0; i < lines.size(); ++i)
    if (lines[i].rfind(prefix, 0) == 0) return i;
  return lines.size();
}

class SlurmPendingTest : public SlurmClusterTest {
 protected:
  // Another job that takes the whole node, running; its Slurm id.
  std::string hold_the_node() {
    const std::string id = trimmed(cluster_->client(
        {"sbatch", "--parsable", "--exclusive", "--job-name=blocker", "--output=/dev/null", "--chdir=/tmp",
         "--wrap", "sleep 600"}));
    EXPECT_FALSE(id.empty());
    EXPECT_TRUE(eventually(
        [&] { return contains(cluster_->client({"squeue", "--noheader", "--format=%T", "--jobs=" + id}), "RUNNING"); },
        60));
    return id;
  }
  // The job as GetJob shows it once it waits in Slurm for the node.
  v1::Job waiting_for_resources(v1::ChuteService::Stub& stub, const std::string& id) {
    v1::Job job;
    EXPECT_TRUE(eventually(
        [&] {
          job = get_job(stub, id);
          return contains(job.reason(), "waiting in Slurm: Resources");
        },
        60))
        << v1::Job::State_Name(job.state()) << " (" << job.reason() << ")";
    return job;
  }
};

TEST_F(SlurmPendingTest, AJobPendingInSlurmIsQueuedWithSlurmsReasonUntilItsRunBegins) {
  TempDir data;
  Chuted d(data.path(), kSlurmFlags);
  const std::string blocker = hold_the_node();
  v1::Job job;
  ASSERT_TRUE(submit(d.stub(), settled_spec(), &job).ok());
  const std::string id = job.id();
  job = waiting_for_resources(d.stub(), id);
  EXPECT_EQ(job.state(), v1::Job::QUEUED);
  EXPECT_EQ(job.start_time_unix_ms(), 0);
  // It stays so, poll after poll, while Slurm holds it.
  for (int i = 0; i < 6; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    job = get_job(d.stub(), id);
    EXPECT_EQ(job.state(), v1::Job::QUEUED) << job.reason();
    EXPECT_TRUE(contains(job.reason(), "waiting in Slurm: Resources")) << job.reason();
  }
  // `chute status` says the same.
  const auto status = run_process({CHUTE_BIN, "status", id, "--server", d.address()}, 60);
  EXPECT_EQ(status.exit_status, 0) << status.err;
  EXPECT_TRUE(contains(status.out, "state: QUEUED (waiting in Slurm: Resources")) << status.out;
  EXPECT_FALSE(contains(status.out, "RUNNING")) << status.out;
  // And `chute ls`, on the job's line.
  const auto ls = run_process({CHUTE_BIN, "ls", "--server", d.address()}, 60);
  EXPECT_EQ(ls.exit_status, 0) << ls.err;
  EXPECT_TRUE(contains(ls.out, "(waiting in Slurm: Resources")) << ls.out;

  cluster_->client({"scancel", blocker});
  EXPECT_TRUE(eventually([&] { return get_job(d.stub(), id).state() != v1::Job::QUEUED; }, 60));
  const auto end = wait_terminal(d.stub(), id, 120);
  EXPECT_EQ(end.state(), v1::Job::SUCCEEDED) << end.reason();
  EXPECT_GT(end.start_time_unix_ms(), 0);

  // `chute watch`'s events: QUEUED, Slurm's reason, then RUNNING before the
  // run's first event, then SUCCEEDED; RUNNING once.
  const auto lines = event_lines(d.stub(), id, 30);
  std::string all;
  for (const auto& l : lines) all += l + "\n";
  const auto waiting = index_of(lines, "log: waiting in Slurm: Resources");
  const auto running = index_of(lines, "RUNNING: running (Slurm job ");
  const auto first_run = index_of(lines, "run");
  EXPECT_LT(waiting, running) << all;
  EXPECT_LT(running, first_run) << all;
  EXPECT_LT(running, index_of(lines, "log: started on")) << all;
  EXPECT_EQ(lines.back().rfind("SUCCEEDED", 0), 0u) << all;
  EXPECT_EQ(std::count_if(lines.begin(), lines.end(), [](const std::string& l) { return l.rfind("RUNNING", 0) == 0; }),
            1)
      << all;
}

// chuted killed -9 while its job waits in Slurm: the next chuted re-adopts
// it (submits it no second time), still QUEUED with the reason, and it runs
// once the node is free.
TEST_F(SlurmPendingTest, AJobPendingInSlurmWhenChutedIsKilledIsReadoptedStillQueued) {
  TempDir data;
  const auto flags = [] {
    auto f = kSlurmFlags;
    f.push_back("--listen");
    f.push_back("127.0.0.1:" + std::to_string(free_port()));
    return f;
  }();
  const std::string blocker = hold_the_node();
  std::string id;
  {
    Chuted d(data.path(), flags);
    v1::Job job;
    ASSERT_TRUE(submit(d.stub(), settled_spec(), &job).ok());
    id = job.id();
    waiting_for_resources(d.stub(), id);
    d.kill9();
  }
  Chuted d(data.path(), flags);
  for (int i = 0; i < 6; ++i) {
    const auto job = get_job(d.stub(), id);
    EXPECT_EQ(job.state(), v1::Job::QUEUED) << job.reason();
    EXPECT_EQ(job.queue_position(), 0);  // not in chuted's own queue: in Slurm's
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  EXPECT_TRUE(contains(get_job(d.stub(), id).reason(), "waiting in Slurm")) << get_job(d.stub(), id).reason();
  cluster_->client({"scancel", blocker});
  const auto end = wait_terminal(d.stub(), id, 120);
  EXPECT_EQ(end.state(), v1::Job::SUCCEEDED) << end.reason();
  const auto lines = event_lines(d.stub(), id, 30);
  EXPECT_EQ(std::count_if(lines.begin(), lines.end(),
                          [](const std::string& l) { return l.rfind("log: submitted to Slurm", 0) == 0; }),
            1);
}

}  // namespace
}  // namespace chute
