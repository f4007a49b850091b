// Exact checkpoints: a run stopped (in either phase) and resumed from its
// checkpoint gives results bit-identical to an uninterrupted run.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/checkpoint.h"
#include "core/chute_run.h"
#include "temp_dir.h"

namespace chute {
namespace {

RunConfig small_run() {
  RunConfig cfg;
  cfg.geometry.base_length = 6.0;
  cfg.geometry.base_width = 6.0;
  cfg.geometry.flowing_particles = 300;
  cfg.contact.gamma_n = ContactParams::gamma_n_for_restitution(cfg.contact.kn, 0.88);
  cfg.angle_deg = 24.0;
  cfg.equilibrate_time = 1.0;
  cfg.sample_time = 1.0;
  cfg.profile_interval = 0.02;
  return cfg;
}

void expect_identical(const RunResults& a, const RunResults& b) {
  EXPECT_EQ(a.steps_equilibrate, b.steps_equilibrate);
  EXPECT_EQ(a.steps_sample, b.steps_sample);
  EXPECT_EQ(a.timeseries.t, b.timeseries.t);
  EXPECT_EQ(a.timeseries.ke_per_particle, b.timeseries.ke_per_particle);
  EXPECT_EQ(a.timeseries.vx_mean, b.timeseries.vx_mean);
  EXPECT_EQ(a.timeseries.n_c, b.timeseries.n_c);
  EXPECT_EQ(a.profiles.z, b.profiles.z);
  EXPECT_EQ(a.profiles.phi, b.profiles.phi);
  EXPECT_EQ(a.profiles.vx, b.profiles.vx);
  EXPECT_EQ(a.profiles.granular_temperature, b.profiles.granular_temperature);
  EXPECT_EQ(a.profiles.stress_measured, b.profiles.stress_measured);
  EXPECT_EQ(a.profiles.tau_c_mean_star, b.profiles.tau_c_mean_star);
  EXPECT_EQ(a.contacts.linear_density, b.contacts.linear_density);
  EXPECT_EQ(a.contacts.log_density, b.contacts.log_density);
  EXPECT_EQ(a.contacts.slab_log_density, b.contacts.slab_log_density);
  EXPECT_EQ(a.contacts.slab_linear_density, b.contacts.slab_linear_density);
  EXPECT_EQ(a.contacts.bulk.count, b.contacts.bulk.count);
  EXPECT_EQ(a.contacts.bulk.mean_tau_star, b.contacts.bulk.mean_tau_star);
  EXPECT_EQ(a.contacts.censored, b.contacts.censored);
  EXPECT_EQ(a.contacts.base_count, b.contacts.base_count);
  EXPECT_EQ(a.contacts.n_c, b.contacts.n_c);
  EXPECT_EQ(a.rheology.fit.kappa, b.rheology.fit.kappa);
  EXPECT_EQ(a.rheology.fit.beta, b.rheology.fit.beta);
  EXPECT_EQ(a.rheology.h, b.rheology.h);
}

class CheckpointResume : public ::testing::TestWithParam<std::pair<int, std::int64_t>> {};

TEST_P(CheckpointResume, GivesBitIdenticalResults) {
  const auto [threads, stop_step] = GetParam();
  RunConfig cfg = small_run();
  cfg.threads = threads;
  const RunResults whole = run_chute(cfg, nullptr, RunControl{});
  ASSERT_GT(whole.contacts.bulk.count, 100);

  const chute::test_support::TempDir dir;
  RunControl control;
  control.checkpoint_path = (dir / "checkpoint.h5").string();
  control.spec_json = "{\"test\": 1}";
  control.stop_after_step = stop_step;
  const RunResults first = run_chute(cfg, nullptr, control);
  ASSERT_TRUE(first.interrupted);
  ASSERT_TRUE(std::filesystem::exists(control.checkpoint_path));
  control.stop_after_step = -1;
  const RunResults resumed = resume_chute(cfg, nullptr, control);
  EXPECT_FALSE(resumed.interrupted);
  expect_identical(whole, resumed);
}

// Stopped while equilibrating and while sampling, on one and two threads.
INSTANTIATE_TEST_SUITE_P(Phases, CheckpointResume,
                         ::testing::Values(std::pair<int, std::int64_t>{1, 4'321},
                                           std::pair<int, std::int64_t>{1, 14'000},
                                           std::pair<int, std::int64_t>{2, 14'000}));

TEST(Checkpoint, RefusesAnotherJobsCheckpoint) {
  RunConfig cfg = small_run();
  const chute::test_support::TempDir dir;
  RunControl control;
  control.checkpoint_path = (dir / "checkpoint.h5").string();
  control.spec_json = "job A";
  control.stop_after_step = 100;
  run_chute(cfg, nullptr, control);
  control.spec_json = "job B";
  control.stop_after_step = -1;
  EXPECT_THROW(resume_chute(cfg, nullptr, control), std::runtime_error);
  control.checkpoint_path = (dir / "missing.h5").string();
  EXPECT_THROW(resume_chute(cfg, nullptr, control), std::runtime_error);
}

}  // namespace
}  // namespace chute
