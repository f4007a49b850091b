// A job that starts from a LAMMPS data file, submitted over gRPC: the file
// travels in SubmitJobRequest.initial_state (content and SHA-256, bounded
// by --max-upload-mb), is stored in the job's directory as
// initial_state.data and named so by the stored spec; the path in the
// client's spec is never opened (here it does not exist on the daemon's
// machine at all).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/chute_builder.h"
#include "core/lammps_data.h"
#include "common/sha256.h"
#include "tests/chuted_harness.h"
#include "tests/test_files.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

std::string sha256_hex(const std::string& bytes) {
  chute::Sha256 h;
  h.update(bytes);
  return h.hex();
}

// Where the client has its file; nothing is there on this machine.
constexpr const char* kClientPath = "/nonexistent/home/alice/piles/start.data";

// A 150-sphere pile as a LAMMPS data file.
std::string pile_data(const fs::path& dir) {
  ChuteGeometry g;
  g.base_length = 6.0;
  g.base_width = 5.0;
  g.flowing_particles = 150;
  const ChuteState state = build_chute(g);
  write_lammps_data((dir / "start.data").string(), state.box, state.particles);
  return read_text(dir / "start.data");
}

v1::JobSpec spec_from_file(double sample_tau = 0.05) {
  auto spec = quick_spec();
  spec.mutable_geometry()->Clear();
  spec.mutable_geometry()->set_initial_state_lammps_data(kClientPath);
  spec.mutable_run()->set_sample_tau(sample_tau);
  return spec;
}

v1::SubmitJobRequest request(const v1::JobSpec& spec, const std::string& content, const std::string& id) {
  v1::SubmitJobRequest req;
  req.set_request_id(id);
  *req.mutable_spec() = spec;
  req.mutable_initial_state()->set_name("start.data");
  req.mutable_initial_state()->set_content(content);
  req.mutable_initial_state()->set_sha256_hex(sha256_hex(content));
  return req;
}

grpc::Status send(v1::ChuteService::Stub& stub, const v1::SubmitJobRequest& req, v1::SubmitJobResponse* resp = nullptr) {
  v1::SubmitJobResponse ignored;
  auto ctx = deadline_context(30);
  return stub.SubmitJob(ctx.get(), req, resp ? resp : &ignored);
}

std::size_t files_in(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return 0;
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

TEST(ChutedUpload, TheFileTravelsWithTheJobAndIsStoredInItsDirectory) {
  TempDir dir;
  Chuted d(dir / "data");
  const std::string content = pile_data(dir.path());
  v1::SubmitJobResponse resp;
  const auto status = send(d.stub(), request(spec_from_file(), content, "up-1"), &resp);
  ASSERT_TRUE(status.ok()) << status.error_message();
  const v1::Job job = resp.job();
  // The stored spec names the stored file, relative to the job's directory;
  // the geometry comes from the file.
  EXPECT_EQ(job.spec().geometry().initial_state_lammps_data(), "initial_state.data");
  EXPECT_EQ(job.spec().geometry().flowing_particles(), 150);
  EXPECT_EQ(job.spec().geometry().base_width_d(), 5.0);
  const fs::path job_dir = dir / "data" / "jobs" / job.id();
  EXPECT_EQ(read_text(job_dir / "initial_state.data"), content);
  EXPECT_EQ(files_in(dir / "data" / "jobs" / ".incoming"), 0u) << "nothing staged is left behind";
  ASSERT_EQ(wait_terminal(d.stub(), job.id()).state(), v1::Job::SUCCEEDED);

  // A retry with the same file is the same job; with another file it is not.
  ASSERT_TRUE(send(d.stub(), request(spec_from_file(), content, "up-1"), &resp).ok());
  EXPECT_FALSE(resp.created());
  EXPECT_EQ(resp.job().id(), job.id());
  std::string other = content;
  other.replace(other.find('\n'), 1, " (edited)\n");  // the title line: still a valid file
  EXPECT_EQ(send(d.stub(), request(spec_from_file(), other, "up-1")).error_code(), grpc::StatusCode::ALREADY_EXISTS);

  // The fetched results hold the input their spec.json names.
  const Fetched f = fetch_results(d.stub(), job.id());
  ASSERT_TRUE(f.status.ok()) << f.status.error_message();
  EXPECT_TRUE(f.problems.empty()) << testing::PrintToString(f.problems);
  ASSERT_TRUE(f.data.count("initial_state.data"));
  EXPECT_EQ(f.data.at("initial_state.data"), content);
  EXPECT_TRUE(contains(f.data.at("spec.json"), "\"initial_state.data\""));
}

TEST(ChutedUpload, AMissingDamagedOrBadFileIsRefusedNamingTheField) {
  TempDir dir;
  Chuted d(dir / "data");
  const std::string content = pile_data(dir.path());

  // The client's path alone: refused, never opened.
  v1::SubmitJobRequest req = request(spec_from_file(), content, "bad-1");
  req.clear_initial_state();
  auto s = send(d.stub(), req);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(s.error_message(), "initial_state is required")) << s.error_message();
  EXPECT_TRUE(contains(s.error_message(), "spec.geometry.initial_state_lammps_data")) << s.error_message();

  // A file without a spec that names one.
  req = request(quick_spec(), content, "bad-2");
  s = send(d.stub(), req);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(s.error_message(), "initial_state is given")) << s.error_message();

  // Damaged on the way.
  req = request(spec_from_file(), content, "bad-3");
  req.mutable_initial_state()->set_content(content.substr(0, content.size() / 2));
  s = send(d.stub(), req);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(s.error_message(), "initial_state.sha256_hex is " + sha256_hex(content)))
      << s.error_message();
  req.mutable_initial_state()->clear_sha256_hex();
  s = send(d.stub(), req);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(s.error_message(), "initial_state.sha256_hex is required")) << s.error_message();

  // Not a LAMMPS data file: named as the client sent it, not where the
  // daemon kept it meanwhile.
  s = send(d.stub(), request(spec_from_file(), "no data here\n", "bad-4"));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(s.error_message(), "spec.geometry.initial_state_lammps_data")) << s.error_message();
  EXPECT_TRUE(contains(s.error_message(), "initial_state 'start.data'")) << s.error_message();
  EXPECT_FALSE(contains(s.error_message(), ".incoming")) << s.error_message();

  // A spec that contradicts its file.
  auto spec = spec_from_file();
  spec.mutable_geometry()->set_flowing_particles(151);
  s = send(d.stub(), request(spec, content, "bad-5"));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(s.error_message(), "spec.geometry.flowing_particles")) << s.error_message();

  // Nothing was stored, nothing is left staged.
  v1::ListJobsRequest list;
  v1::ListJobsResponse jobs;
  auto ctx = deadline_context();
  ASSERT_TRUE(d.stub().ListJobs(ctx.get(), list, &jobs).ok());
  EXPECT_EQ(jobs.jobs_size(), 0);
  EXPECT_EQ(files_in(dir / "data" / "jobs" / ".incoming"), 0u);
}

TEST(ChutedUpload, TheSizeIsBoundedByMaxUploadMb) {
  TempDir dir;
  Chuted d(dir / "data", {"--max-upload-mb", "1"});
  const std::string content = pile_data(dir.path());
  ASSERT_TRUE(send(d.stub(), request(spec_from_file(), content, "small")).ok());
  // Just over the limit: the daemon names the size, the limit and the flag.
  const std::string big(1024 * 1024 + 1, '#');
  auto s = send(d.stub(), request(spec_from_file(), big, "big"));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(contains(s.error_message(), "initial_state is 1048577 bytes, above the limit of 1048576 (--max-upload-mb 1)"))
      << s.error_message();
  // Far over it: gRPC refuses the message before it is read, naming both sizes.
  s = send(d.stub(), request(spec_from_file(), std::string(4 * 1024 * 1024, '#'), "huge"));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(contains(s.error_message(), "larger than max")) << s.error_message();
  EXPECT_TRUE(serving(d.channel()));
}

// A queued job from an upload survives a crash, and a move of the whole
// data directory (its spec names the file relative to the job's directory).
TEST(ChutedUpload, AQueuedJobFindsItsFileAfterACrash) {
  TempDir dir;
  const std::string content = pile_data(dir.path());
  std::string busy_id, job_id;
  {
    Chuted d(dir / "data", {"--workers", "1"});
    v1::Job busy;
    ASSERT_TRUE(submit(d.stub(), slow_spec(), &busy).ok());
    busy_id = busy.id();
    ASSERT_TRUE(eventually([&] { return get_job(d.stub(), busy_id).state() == v1::Job::RUNNING; }));
    v1::SubmitJobResponse resp;
    ASSERT_TRUE(send(d.stub(), request(spec_from_file(), content, "queued"), &resp).ok());
    job_id = resp.job().id();
    EXPECT_EQ(get_job(d.stub(), job_id).state(), v1::Job::QUEUED);
    d.kill9();
  }
  fs::rename(dir / "data", dir / "moved");
  Chuted d(dir / "moved", {"--workers", "1"});
  grpc::Status s;
  v1::CancelJobRequest cancel;
  cancel.set_job_id(busy_id);
  v1::Job cancelled;
  auto ctx = deadline_context();
  ASSERT_TRUE(d.stub().CancelJob(ctx.get(), cancel, &cancelled).ok());
  const v1::Job done = wait_terminal(d.stub(), job_id, 120);
  EXPECT_EQ(done.state(), v1::Job::SUCCEEDED) << done.reason();
}

}  // namespace
}  // namespace chute
