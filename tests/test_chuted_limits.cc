// The admin's limits on what a job may ask for, end to end: the size of its
// spec, its cost (flowing spheres x steps) and the free disk space under
// which no new job is taken (nor a queued one started). Each refusal is
// RESOURCE_EXHAUSTED naming the limit and the job's figure.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <thread>

#include "jobs/spec_convert.h"
#include "tests/chuted_harness.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(ChutedLimits, SpecSizeNamesTheLimitAndTheSpecsSize) {
  TempDir dir;
  Chuted d(dir.path(), {"--max-spec-bytes", "1000"});
  ASSERT_TRUE(submit(d.stub(), quick_spec(), nullptr).ok());
  auto spec = quick_spec();
  spec.set_name(std::string(2000, 'x'));
  const auto status = submit(d.stub(), spec, nullptr);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(contains(status.error_message(), "--max-spec-bytes")) << status.error_message();
  EXPECT_TRUE(contains(status.error_message(), "limit of 1000")) << status.error_message();
  EXPECT_TRUE(contains(status.error_message(), "spec is " + std::to_string(spec.ByteSizeLong()) + " bytes"))
      << status.error_message();
}

TEST(ChutedLimits, CostNamesTheLimitAndTheJobsParticleSteps) {
  // The quick spec's cost, from the step the daemon reports it uses:
  // 100 spheres x (0.05 + 0.05 tau) / dt.
  const double dt = job::filled_spec(quick_spec()).derived().dt_tau();
  const long long steps = std::llround(0.05 / dt) + std::llround(0.05 / dt);
  const long long cost = 100 * steps;
  ASSERT_GT(cost, 10000);

  TempDir dir;
  // Just enough for the quick spec, not for one with one more sphere.
  Chuted d(dir.path(), {"--max-job-particle-steps", std::to_string(cost)});
  v1::Job job;
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &job).ok());
  auto spec = quick_spec();
  spec.mutable_geometry()->set_flowing_particles(101);
  auto status = submit(d.stub(), spec, nullptr);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  const std::string& m = status.error_message();
  EXPECT_TRUE(contains(m, "--max-job-particle-steps")) << m;
  EXPECT_TRUE(contains(m, "101 flowing spheres x " + std::to_string(steps) + " steps")) << m;
  char value[64];
  std::snprintf(value, sizeof value, "costs %.4g particle-steps", 101.0 * static_cast<double>(steps));
  EXPECT_TRUE(contains(m, value)) << m << " (expected " << value << ")";
  // Longer sampling costs more steps too.
  spec = quick_spec();
  spec.mutable_run()->set_sample_tau(0.1);
  EXPECT_EQ(submit(d.stub(), spec, nullptr).error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(wait_terminal(d.stub(), job.id()).state(), v1::Job::SUCCEEDED);
}

TEST(ChutedLimits, LowFreeDiskRefusesNewJobsAndHoldsQueuedOnes) {
  TempDir dir;
  v1::Job queued;
  {
    Chuted d(dir.path(), {"--workers", "1"});
    v1::Job running;
    ASSERT_TRUE(submit(d.stub(), slow_spec(), &running).ok());
    ASSERT_TRUE(submit(d.stub(), quick_spec(), &queued).ok());
    ASSERT_EQ(d.terminate().exit_status, 0);  // both queued now
  }
  const auto free_mb = static_cast<long long>(std::filesystem::space(dir.path()).available / (1024 * 1024));
  // A threshold above what the temporary directory's disk has free.
  const long long threshold = free_mb + 1000000;
  Chuted d(dir.path(), {"--workers", "1", "--min-free-disk-mb", std::to_string(threshold)});
  const auto status = submit(d.stub(), quick_spec(), nullptr);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(contains(status.error_message(), "--min-free-disk-mb")) << status.error_message();
  EXPECT_TRUE(contains(status.error_message(), "limit of " + std::to_string(threshold) + " MB"))
      << status.error_message();
  // Nothing was stored, and the jobs queued before wait.
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  v1::ListJobsRequest req;
  v1::ListJobsResponse resp;
  auto ctx = deadline_context();
  ASSERT_TRUE(d.stub().ListJobs(ctx.get(), req, &resp).ok());
  ASSERT_EQ(resp.jobs_size(), 2);
  for (const auto& job : resp.jobs()) EXPECT_EQ(job.state(), v1::Job::QUEUED) << job.id();
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir / "jobs"), std::filesystem::directory_iterator()),
            2);
}

}  // namespace
}  // namespace chute
