// Memory, end to end: a job whose estimated peak memory is over
// --max-job-memory-mb is refused at submit, naming the estimate and the
// limit; and a job that still runs out of memory (here: chuted under a
// lowered address-space limit, admission set high) ends FAILED saying so,
// while the daemon and its other jobs go on.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "jobs/job_memory.h"
#include "jobs/spec_convert.h"
#include "tests/chuted_harness.h"
#include "tests/test_files.h"
#include "tests/service_specs.h"
#include "tests/subprocess.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

// 10 million spheres over a 100 x 100 d base (the particle-step limit is
// raised for it): some 7 GB, and over 1 GB for its particles alone, which
// the run allocates first.
v1::JobSpec big_spec() {
  auto spec = quick_spec();
  spec.set_name("big");
  spec.mutable_geometry()->set_base_length_d(100.0);
  spec.mutable_geometry()->set_base_width_d(100.0);
  spec.mutable_geometry()->set_flowing_particles(10'000'000);
  return spec;
}

std::int64_t estimate_mb(const v1::JobSpec& spec) {
  const auto m = job::job_memory(job::to_run_config(job::filled_spec(spec)));
  return static_cast<std::int64_t>(std::ceil(m.bytes / (1024.0 * 1024.0)));
}

TEST(ChutedMemory, AJobOverTheMemoryLimitIsRefusedNamingTheEstimateAndTheLimit) {
  const std::int64_t mb = estimate_mb(big_spec());
  ASSERT_GT(mb, 5000) << "1e7 spheres need several GB";
  ASSERT_LT(mb, 10000) << "and not absurdly more: about 750 B a sphere";
  TempDir dir;
  Chuted d(dir / "data", {"--max-job-memory-mb", "1000", "--max-job-particle-steps", "1e18"});
  ASSERT_TRUE(submit(d.stub(), quick_spec(), nullptr).ok()) << "a small job fits";
  const auto s = submit(d.stub(), big_spec(), nullptr);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(contains(s.error_message(), "needs an estimated " + std::to_string(mb) + " MB")) << s.error_message();
  EXPECT_TRUE(contains(s.error_message(), "limit of 1000 MB (--max-job-memory-mb)")) << s.error_message();
}

// The estimate follows what grows: spheres, and slabs with the pile's
// height (a tall, narrow pile holds many slabs of histograms).
TEST(ChutedMemory, TheEstimateGrowsWithSpheresAndSlabs) {
  auto spec = quick_spec();
  const auto small = job::job_memory(job::to_run_config(job::filled_spec(spec)));
  spec.mutable_geometry()->set_flowing_particles(200);
  const auto twice = job::job_memory(job::to_run_config(job::filled_spec(spec)));
  EXPECT_GT(twice.bytes, small.bytes);
  EXPECT_GT(twice.slabs, small.slabs);
  spec.mutable_geometry()->set_flowing_particles(100'000'000);
  const auto tall = job::job_memory(job::to_run_config(job::filled_spec(spec)));
  // 1e8 spheres on 5 x 5 d: 3.5e6 d high, each slab's histograms about 30 kB.
  EXPECT_GT(tall.slabs, 4'000'000);
  EXPECT_GT(tall.bytes, 1e8 * 700 + 4e6 * 30e3);
}

TEST(ChutedMemory, AnAllocationFailureFailsTheJobOnlySayingOutOfMemory) {
  TempDir dir;
  const fs::path data = dir / "data";
  // Address space for the daemon (about 0.9 GB of it reserved at start:
  // thread stacks, malloc arenas) and small jobs, not for 1 GB more.
  ChildProcess daemon({"/bin/sh", "-c", "ulimit -v 1600000 && exec \"$0\" \"$@\"", CHUTED_BIN, "--listen",
                       "127.0.0.1:0", "--data-dir", data.string(), "--insecure-no-auth", "--log-level", "warn",
                       "--max-job-memory-mb", "1000000", "--max-job-particle-steps", "1e18"});
  ASSERT_TRUE(eventually([&] { return fs::exists(data / "chuted.addr"); }, 30)) << daemon.stderr_so_far();
  std::string address;
  std::getline(std::ifstream(data / "chuted.addr"), address);
  auto stub = v1::ChuteService::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));

  v1::Job big, small;
  ASSERT_TRUE(submit(*stub, big_spec(), &big).ok()) << "admitted: the limit is set high";
  const v1::Job failed = wait_terminal(*stub, big.id(), 60);
  EXPECT_EQ(failed.state(), v1::Job::FAILED);
  EXPECT_TRUE(contains(failed.reason(), "out of memory")) << failed.reason();
  EXPECT_TRUE(contains(failed.reason(), std::to_string(estimate_mb(big_spec())) + " MB")) << failed.reason();
  EXPECT_TRUE(contains(failed.reason(), "spheres")) << failed.reason();
  // The daemon goes on serving, and runs the next job.
  ASSERT_TRUE(submit(*stub, quick_spec(), &small).ok());
  EXPECT_EQ(wait_terminal(*stub, small.id(), 120).state(), v1::Job::SUCCEEDED);
  daemon.send_signal(SIGTERM);
  EXPECT_EQ(daemon.wait(60).exit_status, 0);
}

}  // namespace
}  // namespace chute
