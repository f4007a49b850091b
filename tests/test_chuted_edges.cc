// chuted at its edges, end to end: a second daemon on a port in use, a
// ListJobs state filter no state has, and FetchResults sending every file
// a job produced.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/chuted_harness.h"
#include "tests/test_files.h"
#include "tests/service_specs.h"
#include "tests/subprocess.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

// Without SO_REUSEPORT refused, the kernel would split the connections
// between the two daemons and their two job lists.
TEST(ChutedEdges, ASecondDaemonOnAPortInUseIsRefused) {
  TempDir dir;
  Chuted first(dir / "first");
  const std::string port = first.address().substr(first.address().rfind(':') + 1);
  const auto second = run_process({CHUTED_BIN, "--listen", first.address(), "--data-dir", (dir / "second").string(),
                                   "--insecure-no-auth", "--log-level", "warn"},
                                  30);
  EXPECT_FALSE(second.timed_out) << "it must not start serving";
  EXPECT_NE(second.exit_status, 0);
  int naming = 0;
  for (const auto& line : lines_of(second.err))
    naming += contains(line, "cannot listen on " + first.address()) && contains(line, "port " + port + " is in use");
  EXPECT_EQ(naming, 1) << second.err;
  EXPECT_FALSE(fs::exists(dir / "second" / "chuted.addr"));
  // The first one goes on, alone on its port.
  ASSERT_TRUE(serving(first.channel()));
  EXPECT_TRUE(submit(first.stub(), quick_spec(), nullptr).ok());
}

grpc::Status list_states(v1::ChuteService::Stub& stub, const std::vector<int>& states, int* jobs = nullptr) {
  v1::ListJobsRequest req;
  for (int s : states) req.add_states(static_cast<v1::Job::State>(s));
  v1::ListJobsResponse resp;
  auto ctx = deadline_context();
  const auto status = stub.ListJobs(ctx.get(), req, &resp);
  if (jobs) *jobs = resp.jobs_size();
  return status;
}

TEST(ChutedEdges, AStateFilterNoStateHasIsInvalidArgument) {
  TempDir dir;
  Chuted d(dir / "data");
  v1::Job job;
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &job).ok());
  ASSERT_EQ(wait_terminal(d.stub(), job.id()).state(), v1::Job::SUCCEEDED);
  int jobs = 0;
  ASSERT_TRUE(list_states(d.stub(), {v1::Job::SUCCEEDED}, &jobs).ok());
  EXPECT_EQ(jobs, 1);
  // Not an empty OK, as if there were no such jobs.
  for (int bad : {9, -1, 0}) {
    const auto s = list_states(d.stub(), {v1::Job::SUCCEEDED, bad});
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << bad;
    EXPECT_TRUE(contains(s.error_message(), "states[1] = " + std::to_string(bad) + " is not a job state"))
        << s.error_message();
    EXPECT_TRUE(contains(s.error_message(), "QUEUED, RUNNING, SUCCEEDED, FAILED, CANCELLED")) << s.error_message();
  }
}

// A request may be as large as an upload (--max-upload-mb); an error that
// quotes what it sent stays a few kB, or the answer itself would fail.
TEST(ChutedEdges, AnErrorQuotingAHugeIdStaysSmall) {
  TempDir dir;
  Chuted d(dir / "data");
  v1::GetJobRequest req;
  req.set_job_id("j" + std::string(3 * 1024 * 1024, '0'));
  v1::Job job;
  auto ctx = deadline_context();
  const auto s = d.stub().GetJob(ctx.get(), req, &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_LE(s.error_message().size(), 4200u);
  EXPECT_TRUE(contains(s.error_message(), "more bytes)")) << s.error_message().substr(0, 100);
}

TEST(ChutedEdges, FetchResultsSendsEveryFileTheJobProduced) {
  TempDir dir;
  Chuted d(dir / "data");
  auto spec = quick_spec();
  spec.mutable_output()->set_dump_interval_tau(0.01);
  spec.mutable_output()->set_write_final_lammps_data(true);
  v1::Job job;
  ASSERT_TRUE(submit(d.stub(), spec, &job).ok());
  ASSERT_EQ(wait_terminal(d.stub(), job.id()).state(), v1::Job::SUCCEEDED);
  const fs::path job_dir = dir / "data" / "jobs" / job.id();
  // Something that is no product of the run, beside them.
  std::ofstream(job_dir / "results.h5.tmp") << "half";

  const Fetched f = fetch_results(d.stub(), job.id());
  ASSERT_TRUE(f.status.ok()) << f.status.error_message();
  EXPECT_TRUE(f.problems.empty()) << testing::PrintToString(f.problems);  // sizes, offsets, SHA-256s
  std::vector<std::string> names;
  for (const auto& [name, bytes] : f.data) names.push_back(name);
  EXPECT_EQ(names, (std::vector<std::string>{"events.jsonl", "final.data", "final_state.h5", "results.h5",
                                             "spec.json", "trajectory.lammpstrj"}));
  for (const auto& name : names) {
    EXPECT_EQ(f.data.at(name), read_text(job_dir / name)) << name;
    EXPECT_EQ(f.sha256.at(name).size(), 64u) << name;
  }
  EXPECT_TRUE(contains(f.data.at("trajectory.lammpstrj"), "ITEM: TIMESTEP"));
  EXPECT_TRUE(contains(f.data.at("final.data"), "Atoms"));
}

// A job that SUCCEEDED before chute kept final states (its directory has
// none) is still fetched, with what it has.
TEST(ChutedEdges, AJobWithoutAFinalStateIsStillFetched) {
  TempDir dir;
  Chuted d(dir / "data");
  v1::Job job;
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &job).ok());
  ASSERT_EQ(wait_terminal(d.stub(), job.id()).state(), v1::Job::SUCCEEDED);
  ASSERT_TRUE(fs::remove(dir / "data" / "jobs" / job.id() / "final_state.h5"));
  const Fetched f = fetch_results(d.stub(), job.id());
  ASSERT_TRUE(f.status.ok()) << f.status.error_message();
  std::vector<std::string> names;
  for (const auto& [name, bytes] : f.data) names.push_back(name);
  EXPECT_EQ(names, (std::vector<std::string>{"events.jsonl", "results.h5", "spec.json"}));
}

}  // namespace
}  // namespace chute
