// ExtendJob through a real chuted (and `chute extend` through the real
// binary): a SUCCEEDED job sampled on gives, bit for bit, the results of a
// job that asked for the whole sampling from the start; its events number
// on; what cannot be extended is refused with the right code.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/results_file.h"
#include "tests/chuted_harness.h"
#include "tests/service_specs.h"
#include "tests/subprocess.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

bool same(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

v1::JobSpec spec_sampling(double sample_tau) {
  auto spec = settled_spec();
  spec.set_name("extend");
  spec.mutable_run()->set_equilibrate_tau(0.5);
  spec.mutable_run()->set_sample_tau(sample_tau);
  return spec;
}

RunResults fetched_results(v1::ChuteService::Stub& stub, const std::string& id, const fs::path& dir,
                           std::string* spec_json) {
  Fetched f = fetch_results(stub, id);
  EXPECT_TRUE(f.status.ok()) << f.status.error_message();
  EXPECT_TRUE(f.problems.empty());
  const fs::path copy = dir / (id + ".h5");
  std::ofstream(copy, std::ios::binary) << f.data["results.h5"];
  *spec_json = f.data["spec.json"];
  return read_results_file(copy.string());
}

grpc::Status extend(v1::ChuteService::Stub& stub, const std::string& id, double sample_tau, v1::Job* job) {
  v1::ExtendJobRequest req;
  req.set_job_id(id);
  req.set_sample_tau(sample_tau);
  auto ctx = deadline_context();
  return stub.ExtendJob(ctx.get(), req, job);
}

TEST(ChutedExtend, AnExtendedJobEqualsOneThatAskedForTheWholeSampling) {
  TempDir dir;
  Chuted d(dir / "data", {"--workers", "1", "--progress-interval", "0.01"});
  v1::Job whole, part;
  ASSERT_TRUE(submit(d.stub(), spec_sampling(1.25), &whole).ok());
  ASSERT_TRUE(submit(d.stub(), spec_sampling(0.5), &part).ok());
  ASSERT_EQ(wait_terminal(d.stub(), whole.id()).state(), v1::Job::SUCCEEDED);
  ASSERT_EQ(wait_terminal(d.stub(), part.id()).state(), v1::Job::SUCCEEDED);
  const std::int64_t seq_done = get_job(d.stub(), part.id()).last_seq();

  // The first extension over gRPC, the second with `chute extend`.
  v1::Job queued;
  ASSERT_TRUE(extend(d.stub(), part.id(), 0.25, &queued).ok());
  EXPECT_EQ(queued.state(), v1::Job::QUEUED);
  EXPECT_EQ(queued.spec().run().sample_tau(), 0.75);
  ASSERT_EQ(wait_terminal(d.stub(), part.id()).state(), v1::Job::SUCCEEDED);
  const auto cli = run_process({CHUTE_BIN, "extend", part.id(), "--sample-tau", "0.5", "--server", d.address()});
  ASSERT_EQ(cli.exit_status, 0) << cli.err;
  EXPECT_NE(cli.out.find(part.id()), std::string::npos) << cli.out;
  const v1::Job done = wait_terminal(d.stub(), part.id());
  ASSERT_EQ(done.state(), v1::Job::SUCCEEDED) << done.reason();
  EXPECT_EQ(done.spec().run().sample_tau(), 1.25);

  std::string spec_whole, spec_part;
  const RunResults a = fetched_results(d.stub(), whole.id(), dir.path(), &spec_whole);
  const RunResults b = fetched_results(d.stub(), part.id(), dir.path(), &spec_part);
  EXPECT_EQ(spec_part, spec_whole);
  EXPECT_GT(a.contacts.bulk.count, 0);
  EXPECT_EQ(a.steps_sample, b.steps_sample);
  EXPECT_TRUE(same(a.timeseries.t, b.timeseries.t));
  EXPECT_TRUE(same(a.timeseries.ke_per_particle, b.timeseries.ke_per_particle));
  EXPECT_TRUE(same(a.profiles.phi, b.profiles.phi));
  EXPECT_TRUE(same(a.profiles.vx, b.profiles.vx));
  EXPECT_TRUE(same(a.profiles.stress_measured, b.profiles.stress_measured));
  EXPECT_TRUE(same(a.contacts.linear_density, b.contacts.linear_density));
  EXPECT_TRUE(same(a.contacts.slab_count, b.contacts.slab_count));
  EXPECT_EQ(a.contacts.bulk.count, b.contacts.bulk.count);
  EXPECT_TRUE(same(a.contacts.bulk.mean_tau_star, b.contacts.bulk.mean_tau_star));
  EXPECT_EQ(a.contacts.censored, b.contacts.censored);
  EXPECT_TRUE(same(a.rheology.fit.kappa, b.rheology.fit.kappa));
  EXPECT_TRUE(same(a.rheology.omega_mid, b.rheology.omega_mid));
  EXPECT_TRUE(same(a.drift.ke_change, b.drift.ke_change));

  // One event log, numbered on: SUCCEEDED, QUEUED (extended), RUNNING, ...
  const auto events = watch_all(d.stub(), part.id(), 0, 30);
  // Each extension went on from where the run before it ended (a rerun
  // from the start would give the same results): its first progress is
  // past the steps done before, and it says it extends.
  std::int64_t expect_seq = 1, last_step = 0, first_step_after_queue = -1;
  int extending_logs = 0;
  std::vector<v1::Job::State> states;
  for (const auto& r : events) {
    if (!r.has_event()) continue;
    EXPECT_EQ(r.event().seq(), expect_seq++);
    if (r.event().has_state()) {
      states.push_back(r.event().state().state());
      if (r.event().state().state() == v1::Job::QUEUED && last_step > 0) first_step_after_queue = 0;
    }
    if (r.event().has_log() && r.event().log().text().find("extending from final_state.h5") != std::string::npos)
      ++extending_logs;
    if (r.event().has_progress() && r.event().progress().step() > 0) {
      if (first_step_after_queue == 0) {
        first_step_after_queue = r.event().progress().step();
        EXPECT_GT(first_step_after_queue, last_step) << "the extension started over";
      }
      last_step = r.event().progress().step();
    }
  }
  EXPECT_EQ(extending_logs, 2);
  EXPECT_GT(expect_seq - 1, seq_done);
  const std::vector<v1::Job::State> expected = {v1::Job::QUEUED, v1::Job::RUNNING, v1::Job::SUCCEEDED,
                                                v1::Job::QUEUED, v1::Job::RUNNING, v1::Job::SUCCEEDED,
                                                v1::Job::QUEUED, v1::Job::RUNNING, v1::Job::SUCCEEDED};
  EXPECT_EQ(states, expected);
}

TEST(ChutedExtend, WhatCannotBeExtendedIsRefusedWithItsCode) {
  TempDir dir;
  Chuted d(dir / "data", {"--workers", "1"});
  v1::Job running, done;
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &done).ok());
  ASSERT_EQ(wait_terminal(d.stub(), done.id()).state(), v1::Job::SUCCEEDED);
  ASSERT_TRUE(submit(d.stub(), slow_spec(), &running).ok());
  v1::Job j;
  EXPECT_EQ(extend(d.stub(), "jnope", 1.0, &j).error_code(), grpc::StatusCode::NOT_FOUND);
  const auto bad = extend(d.stub(), done.id(), 0.0, &j);
  EXPECT_EQ(bad.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(bad.error_message().find("sample_tau"), std::string::npos) << bad.error_message();
  EXPECT_EQ(extend(d.stub(), done.id(), std::nan(""), &j).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const auto busy = extend(d.stub(), running.id(), 1.0, &j);
  EXPECT_EQ(busy.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(busy.error_message().find("only a SUCCEEDED job"), std::string::npos) << busy.error_message();
  // Without its final state (removed), a finished job cannot go on.
  fs::remove(dir / "data" / "jobs" / done.id() / "final_state.h5");
  EXPECT_EQ(extend(d.stub(), done.id(), 1.0, &j).error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(get_job(d.stub(), done.id()).state(), v1::Job::SUCCEEDED);
  // The CLI refuses a bad flag before calling.
  const auto cli = run_process({CHUTE_BIN, "extend", done.id(), "--sample-tau", "-1", "--server", d.address()});
  EXPECT_EQ(cli.exit_status, 2);
  EXPECT_NE(cli.err.find("--sample-tau -1: expected a time in tau > 0"), std::string::npos) << cli.err;
}

}  // namespace
}  // namespace chute
