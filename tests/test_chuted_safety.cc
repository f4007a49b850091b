// A job that fails ends FAILED with a reason and takes nothing else down
// (a simulation that blows up, a results file that cannot be written), and
// finished jobs' files go after the retention time, end to end.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/chuted_harness.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

TEST(ChutedSafety, AJobThatBlowsUpFailsWithAReasonWhileAnotherSucceeds) {
  TempDir dir;
  Chuted d(dir.path(), {"--workers", "2"});
  v1::Job bad, good;
  ASSERT_TRUE(submit(d.stub(), blow_up_spec(), &bad).ok());
  ASSERT_TRUE(submit(d.stub(), settled_spec(), &good).ok());
  const v1::Job bad_done = wait_terminal(d.stub(), bad.id());
  EXPECT_EQ(bad_done.state(), v1::Job::FAILED);
  EXPECT_NE(bad_done.reason().find("blew up"), std::string::npos) << bad_done.reason();
  // The watcher sees the same reason in the terminal event.
  const auto events = watch_all(d.stub(), bad.id());
  ASSERT_FALSE(events.empty());
  ASSERT_TRUE(events.back().has_event() && events.back().event().has_state());
  EXPECT_EQ(events.back().event().state().state(), v1::Job::FAILED);
  EXPECT_EQ(events.back().event().state().reason(), bad_done.reason());
  // The other job, running beside it, and the daemon are unharmed.
  const v1::Job good_done = wait_terminal(d.stub(), good.id());
  EXPECT_EQ(good_done.state(), v1::Job::SUCCEEDED) << good_done.reason();
  EXPECT_TRUE(serving(d.channel()));
  v1::Job after;
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &after).ok());
  EXPECT_EQ(wait_terminal(d.stub(), after.id()).state(), v1::Job::SUCCEEDED);
}

TEST(ChutedSafety, AResultsWriteErrorFailsThatJobOnly) {
  TempDir dir;
  Chuted d(dir.path(), {"--workers", "1"});
  v1::Job blocker, target, next;
  ASSERT_TRUE(submit(d.stub(), slow_spec(), &blocker).ok());
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &target).ok());
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &next).ok());
  // A directory where the target's results.h5 would be renamed to: the
  // write fails (as root too, which ignores permission bits).
  const fs::path in_the_way = dir / "jobs" / target.id() / "results.h5";
  fs::create_directories(in_the_way);
  std::ofstream(in_the_way / "keep") << "not results\n";
  {
    v1::CancelJobRequest req;
    req.set_job_id(blocker.id());
    v1::Job job;
    auto ctx = deadline_context();
    ASSERT_TRUE(d.stub().CancelJob(ctx.get(), req, &job).ok());
  }
  const v1::Job failed = wait_terminal(d.stub(), target.id());
  EXPECT_EQ(failed.state(), v1::Job::FAILED);
  EXPECT_NE(failed.reason().find("results.h5"), std::string::npos) << failed.reason();
  EXPECT_EQ(wait_terminal(d.stub(), next.id()).state(), v1::Job::SUCCEEDED);
  EXPECT_TRUE(serving(d.channel()));
}

TEST(ChutedSafety, RetentionRemovesFilesAfterTheFetchOrTheLongerUnfetchedTime) {
  TempDir dir;
  // 1.8 s after the first fetch; 9 s after the end when never fetched.
  Chuted d(dir.path(), {"--retention-hours", "0.0005", "--unfetched-retention-hours", "0.0025"});
  v1::Job fetched, unfetched;
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &fetched).ok());
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &unfetched).ok());
  ASSERT_EQ(wait_terminal(d.stub(), fetched.id()).state(), v1::Job::SUCCEEDED);
  ASSERT_EQ(wait_terminal(d.stub(), unfetched.id()).state(), v1::Job::SUCCEEDED);
  const Fetched fetch = fetch_results(d.stub(), fetched.id(), 30);
  ASSERT_TRUE(fetch.status.ok());
  EXPECT_GE(fetch.chunks, 3);
  const fs::path fetched_dir = dir / "jobs" / fetched.id();
  const fs::path unfetched_dir = dir / "jobs" / unfetched.id();
  EXPECT_TRUE(fs::exists(fetched_dir / "results.h5"));  // kept for the retention time
  EXPECT_GT(get_job(d.stub(), fetched.id()).fetch_time_unix_ms(), 0);

  ASSERT_TRUE(eventually([&] { return !fs::exists(fetched_dir); }, 30));
  // The never-fetched one outlives it.
  EXPECT_TRUE(fs::exists(unfetched_dir / "results.h5"));
  EXPECT_EQ(get_job(d.stub(), unfetched.id()).removed_time_unix_ms(), 0);

  // The job itself is still known, its results are not, and asking does
  // not bring its directory back.
  const v1::Job removed = get_job(d.stub(), fetched.id());
  EXPECT_EQ(removed.state(), v1::Job::SUCCEEDED);
  EXPECT_GT(removed.removed_time_unix_ms(), 0);
  const auto status = fetch_results(d.stub(), fetched.id(), 30).status;
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(status.error_message().find("retention"), std::string::npos) << status.error_message();
  grpc::Status watch_status;
  const auto watched = watch_all(d.stub(), fetched.id(), 0, 10, &watch_status);
  EXPECT_TRUE(watch_status.ok()) << watch_status.error_message();
  ASSERT_EQ(watched.size(), 1u);  // the snapshot only
  EXPECT_TRUE(watched[0].has_snapshot());
  EXPECT_FALSE(fs::exists(fetched_dir));

  ASSERT_TRUE(eventually([&] { return !fs::exists(unfetched_dir); }, 30));
  EXPECT_GT(get_job(d.stub(), unfetched.id()).removed_time_unix_ms(), 0);
  EXPECT_EQ(get_job(d.stub(), unfetched.id()).fetch_time_unix_ms(), 0);
}

}  // namespace
}  // namespace chute
