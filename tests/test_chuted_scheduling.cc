// chuted's fair scheduling, end to end: owners take turns for the workers,
// a priority orders an owner's own queue (and survives a restart), and the
// per-owner and global queue limits and the per-owner running limit hold;
// `chute submit` sends the owner and priority.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "jobs/job_spec_json.h"
#include "tests/chuted_harness.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

v1::Job::State state_of(v1::ChuteService::Stub& stub, const std::string& id) { return get_job(stub, id).state(); }

void cancel(v1::ChuteService::Stub& stub, const std::string& id) { ASSERT_TRUE(cancel_job(stub, id).ok()) << id; }

// Long enough (about a second on the 2-core development machine; 50
// submits take a fifth of that) that alice's 50 submits end before her
// first job does, short enough that the test runs three of them.
v1::JobSpec sweep_spec() {
  auto spec = settled_spec();
  spec.set_name("sweep");
  spec.mutable_run()->set_sample_tau(12.0);
  return spec;
}

TEST(ChutedScheduling, OneUsersSweepDoesNotStarveAnothersJob) {
  TempDir dir;
  Chuted d(dir.path(), {"--workers", "1"});
  std::vector<v1::Job> a(50);
  for (auto& job : a) ASSERT_TRUE(submit_as(d.stub(), sweep_spec(), "alice", &job).ok());
  v1::Job b;
  ASSERT_TRUE(submit_as(d.stub(), quick_spec(), "bob", &b).ok());
  // Otherwise the test shows nothing: bob came while alice's first job ran.
  EXPECT_EQ(get_job(d.stub(), a[1].id()).state(), v1::Job::QUEUED);
  // When alice's first job ends it is bob's turn, though 49 of alice's
  // jobs were queued before his.
  const v1::Job b_done = wait_terminal(d.stub(), b.id(), 120);
  ASSERT_EQ(b_done.state(), v1::Job::SUCCEEDED) << b_done.reason();
  const v1::Job a3 = wait_terminal(d.stub(), a[2].id(), 120);
  ASSERT_EQ(a3.state(), v1::Job::SUCCEEDED) << a3.reason();
  EXPECT_LT(b_done.start_time_unix_ms(), a3.end_time_unix_ms());
  // The exact turns: alice, bob, alice, alice.
  const v1::Job a1 = get_job(d.stub(), a[0].id());
  const v1::Job a2 = get_job(d.stub(), a[1].id());
  EXPECT_LE(a1.end_time_unix_ms(), b_done.start_time_unix_ms());
  EXPECT_LE(b_done.end_time_unix_ms(), a2.start_time_unix_ms());
  EXPECT_LE(a2.end_time_unix_ms(), a3.start_time_unix_ms());
}

// The order in which the given jobs started.
std::vector<std::string> start_order(v1::ChuteService::Stub& stub, const std::vector<std::string>& ids) {
  std::vector<v1::Job> jobs;
  for (const auto& id : ids) jobs.push_back(wait_terminal(stub, id, 120));
  std::sort(jobs.begin(), jobs.end(),
            [](const v1::Job& x, const v1::Job& y) { return x.start_time_unix_ms() < y.start_time_unix_ms(); });
  std::vector<std::string> order;
  for (const auto& j : jobs) {
    EXPECT_EQ(j.state(), v1::Job::SUCCEEDED) << j.id() << ": " << j.reason();
    order.push_back(j.id());
  }
  return order;
}

TEST(ChutedScheduling, PriorityOrdersAnOwnersQueueAndSurvivesARestart) {
  TempDir dir;
  std::string blocker, p0, p5a, p1, p5b;
  {
    Chuted d(dir.path(), {"--workers", "1"});
    v1::Job job;
    ASSERT_TRUE(submit_as(d.stub(), slow_spec(), "alice", &job).ok());
    blocker = job.id();
    ASSERT_TRUE(eventually([&] { return state_of(d.stub(), blocker) == v1::Job::RUNNING; }));
    for (auto [id, priority] : {std::pair{&p0, 0}, {&p5a, 5}, {&p1, 1}, {&p5b, 5}}) {
      ASSERT_TRUE(submit_as(d.stub(), quick_spec(), "alice", &job, priority).ok());
      EXPECT_EQ(job.priority(), priority);
      *id = job.id();
    }
    // The blocker is checkpointed and queued again, at priority 0.
    ASSERT_EQ(d.terminate().exit_status, 0);
  }
  Chuted d(dir.path(), {"--workers", "1"});
  EXPECT_EQ(get_job(d.stub(), p5b).priority(), 5);
  // Higher first, equal ones oldest first; the blocker (priority 0, the
  // oldest) is cancelled while it waits behind the others.
  cancel(d.stub(), blocker);
  const auto order = start_order(d.stub(), {p0, p5a, p1, p5b});
  EXPECT_EQ(order, (std::vector<std::string>{p5a, p5b, p1, p0}));
  EXPECT_EQ(wait_terminal(d.stub(), blocker).state(), v1::Job::CANCELLED);
}

TEST(ChutedScheduling, QueueLimitsPerOwnerAndGlobalNameTheLimit) {
  TempDir dir;
  Chuted d(dir.path(), {"--workers", "1", "--max-queued-per-user", "2", "--queue-limit", "3"});
  v1::Job running;
  ASSERT_TRUE(submit_as(d.stub(), slow_spec(), "alice", &running).ok());
  ASSERT_TRUE(eventually([&] { return state_of(d.stub(), running.id()) == v1::Job::RUNNING; }));
  ASSERT_TRUE(submit_as(d.stub(), slow_spec(), "alice", nullptr).ok());
  ASSERT_TRUE(submit_as(d.stub(), slow_spec(), "alice", nullptr).ok());
  // alice has 2 queued (her running job does not count).
  auto status = submit_as(d.stub(), slow_spec(), "alice", nullptr);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(status.error_message().find("--max-queued-per-user 2"), std::string::npos) << status.error_message();
  EXPECT_NE(status.error_message().find("'alice'"), std::string::npos) << status.error_message();
  // bob still may, up to the global limit of 3 queued.
  ASSERT_TRUE(submit_as(d.stub(), slow_spec(), "bob", nullptr).ok());
  status = submit_as(d.stub(), slow_spec(), "carol", nullptr);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(status.error_message().find("--queue-limit 3"), std::string::npos) << status.error_message();
  EXPECT_NE(status.error_message().find("3 jobs queued"), std::string::npos) << status.error_message();
}

TEST(ChutedScheduling, LimitsKeyOnTheOwnerTheTokenNames) {
  const TestUser alice{"alice", "user", "alice-5e1f"}, bob{"bob", "user", "bob-77c2"};
  TempDir dir;
  Chuted d(dir.path(), {"--workers", "1", "--max-queued-per-user", "1"}, with_tokens({alice, bob}));
  auto as_alice = d.stub_for(alice.token);
  auto as_bob = d.stub_for(bob.token);
  v1::Job running, queued;
  ASSERT_TRUE(submit(*as_alice, slow_spec(), &running).ok());
  EXPECT_EQ(running.owner(), "alice");
  ASSERT_TRUE(eventually([&] { return state_of(*as_alice, running.id()) == v1::Job::RUNNING; }));
  ASSERT_TRUE(submit(*as_alice, slow_spec(), &queued).ok());
  const auto status = submit(*as_alice, slow_spec(), nullptr);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(status.error_message().find("'alice' has 1 jobs queued already"), std::string::npos)
      << status.error_message();
  // bob's share is his own; and his one job goes before alice's queued one.
  v1::Job his;
  ASSERT_TRUE(submit(*as_bob, quick_spec(), &his).ok());
  EXPECT_EQ(his.owner(), "bob");
  v1::CancelJobRequest req;
  req.set_job_id(running.id());
  v1::Job ignored;
  auto ctx = deadline_context();
  ASSERT_TRUE(as_alice->CancelJob(ctx.get(), req, &ignored).ok());
  EXPECT_EQ(wait_terminal(*as_bob, his.id()).state(), v1::Job::SUCCEEDED);
  EXPECT_TRUE(eventually([&] { return state_of(*as_alice, queued.id()) == v1::Job::RUNNING; }, 10));
  EXPECT_LE(get_job(*as_bob, his.id()).end_time_unix_ms(), get_job(*as_alice, queued.id()).start_time_unix_ms());
}

TEST(ChutedScheduling, RunningLimitPerOwnerLeavesAWorkerForOthers) {
  TempDir dir;
  Chuted d(dir.path(), {"--workers", "2", "--max-running-per-user", "1"});
  v1::Job a1, a2, b1;
  ASSERT_TRUE(submit_as(d.stub(), slow_spec(), "alice", &a1).ok());
  ASSERT_TRUE(submit_as(d.stub(), slow_spec(), "alice", &a2).ok());
  ASSERT_TRUE(eventually([&] { return state_of(d.stub(), a1.id()) == v1::Job::RUNNING; }));
  // A worker is free, but alice runs her one job already.
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  EXPECT_EQ(state_of(d.stub(), a2.id()), v1::Job::QUEUED);
  ASSERT_TRUE(submit_as(d.stub(), slow_spec(), "bob", &b1).ok());
  EXPECT_TRUE(eventually([&] { return state_of(d.stub(), b1.id()) == v1::Job::RUNNING; }, 10));
  EXPECT_EQ(state_of(d.stub(), a2.id()), v1::Job::QUEUED);
  // When her first job ends, her second takes the free worker.
  cancel(d.stub(), a1.id());
  EXPECT_TRUE(eventually([&] { return state_of(d.stub(), a2.id()) == v1::Job::RUNNING; }, 10));
  EXPECT_EQ(state_of(d.stub(), b1.id()), v1::Job::RUNNING);
}

TEST(ChutedScheduling, ChuteSubmitSendsOwnerAndPriority) {
  TempDir dir;
  Chuted d(dir / "data");
  const fs::path spec = dir / "quick.json";
  std::ofstream(spec) << job::job_spec_to_json(quick_spec());
  auto r = run_process({CHUTE_BIN, "submit", spec.string(), "--owner", "carol", "--priority", "3", "--wait",
                        "--server", d.address()});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 1u);
  const v1::Job job = get_job(d.stub(), lines[0]);
  EXPECT_EQ(job.owner(), "carol");
  EXPECT_EQ(job.priority(), 3);
  r = run_process({CHUTE_BIN, "status", lines[0], "--server", d.address()});
  EXPECT_NE(r.out.find("priority: 3"), std::string::npos) << r.out;
  r = run_process({CHUTE_BIN, "submit", spec.string(), "--priority", "high", "--server", d.address()});
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_NE(r.err.find("--priority high"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace chute
