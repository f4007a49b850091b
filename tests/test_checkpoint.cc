// Exact checkpoints: a run stopped (in either phase) and resumed from its
// checkpoint gives results bit-identical to an uninterrupted run.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <string>
#include <vector>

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
  EXPECT_EQ(a.rheology.omega_mid, b.rheology.omega_mid);
  // Bit for bit, NaN (a stretch without a fit) included.
  ASSERT_EQ(a.rheology.omega_mid_blocks.size(), b.rheology.omega_mid_blocks.size());
  EXPECT_EQ(0, std::memcmp(a.rheology.omega_mid_blocks.data(), b.rheology.omega_mid_blocks.data(),
                           a.rheology.omega_mid_blocks.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(&a.rheology.omega_mid_block_err, &b.rheology.omega_mid_block_err, sizeof(double)));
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

// small_run() stopped after `tau` tau (equilibration is 1 tau), its
// checkpoint in dir; the control resumes it.
RunControl stopped_after(const RunConfig& cfg, const chute::test_support::TempDir& dir, double tau) {
  RunControl control;
  control.checkpoint_path = (dir / "checkpoint.h5").string();
  control.spec_json = "{\"test\": 2}";
  control.stop_after_step = std::llround(tau / cfg.effective_dt());
  EXPECT_TRUE(run_chute(cfg, nullptr, control).interrupted);
  return control;
}

// The profile samples of the sampling phase go to its stretches in order,
// each sample to one: the stretches' sample counts add up to the whole's,
// the ones already passed hold a quarter each, and so do their sums.
TEST(Checkpoint, StretchesOfTheSamplingSplitItsProfileSamples) {
  RunConfig cfg = small_run();
  cfg.rheology_stretches = 5;  // not the default
  const chute::test_support::TempDir dir;
  // Into the last stretch: 0.85 tau of the 1 tau sampled.
  RunControl control = stopped_after(cfg, dir, 1.85);
  const ChuteObservers::State o = read_checkpoint(control.checkpoint_path).observers;
  const int n = cfg.rheology_stretches;
  ASSERT_EQ(o.block_samples.size(), static_cast<std::size_t>(n));
  ASSERT_EQ(o.block_sums.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(std::accumulate(o.block_samples.begin(), o.block_samples.end(), std::int64_t{0}),
            o.profile_samples);
  // 0.2 tau per stretch at a sample every 0.02 tau: 10 each (one either
  // way as the steps fall); 0.05 tau of the last one.
  for (int b = 0; b < n - 1; ++b) {
    EXPECT_GE(o.block_samples[b], 9) << b;
    EXPECT_LE(o.block_samples[b], 11) << b;
  }
  EXPECT_GT(o.block_samples.back(), 0);
  EXPECT_LT(o.block_samples.back(), 5);
  // Sampled volume per slab: the stretches' sums make the whole's.
  const std::vector<double>& whole = o.profile_sums.volume;
  ASSERT_FALSE(whole.empty());
  for (std::size_t k = 0; k < whole.size(); ++k) {
    double parts = 0.0;
    for (const auto& s : o.block_sums)
      if (k < s.volume.size()) parts += s.volume[k];
    EXPECT_NEAR(parts, whole[k], 1e-12 * (1.0 + whole[k])) << "slab " << k;
  }
  // Resumed and stopped again later in the last stretch: the stretches
  // passed come back as they were saved, and the last one grows.
  control.stop_after_step = std::llround(1.95 / cfg.effective_dt());
  ASSERT_TRUE(resume_chute(cfg, nullptr, control).interrupted);
  const ChuteObservers::State later = read_checkpoint(control.checkpoint_path).observers;
  ASSERT_EQ(later.block_samples.size(), o.block_samples.size());
  for (int b = 0; b < n - 1; ++b) {
    EXPECT_EQ(later.block_samples[b], o.block_samples[b]) << b;
    EXPECT_EQ(later.block_sums[b].volume, o.block_sums[b].volume) << b;
    EXPECT_EQ(later.block_sums[b].v, o.block_sums[b].v) << b;
  }
  EXPECT_GT(later.block_samples.back(), o.block_samples.back());
}

// A checkpoint written before the stretches existed (no "blocks" in its
// observers group) still resumes; the stretches then hold only what is
// sampled after the resume.
TEST(Checkpoint, ResumesACheckpointWithoutStretches) {
  const RunConfig cfg = small_run();
  const chute::test_support::TempDir dir;
  RunControl control = stopped_after(cfg, dir, 1.5);
  {
    const hid_t file = H5Fopen(control.checkpoint_path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    const hid_t g = H5Gopen2(file, "observers", H5P_DEFAULT);
    ASSERT_GE(g, 0);
    EXPECT_GE(H5Adelete(g, "blocks"), 0);
    for (int b = 0; b < cfg.rheology_stretches; ++b)
      EXPECT_GE(H5Ldelete(g, ("block" + std::to_string(b)).c_str(), H5P_DEFAULT), 0);
    H5Gclose(g);
    H5Fclose(file);
  }
  EXPECT_TRUE(read_checkpoint(control.checkpoint_path).observers.block_sums.empty());
  control.stop_after_step = -1;
  const RunResults resumed = resume_chute(cfg, nullptr, control);
  EXPECT_FALSE(resumed.interrupted);
  EXPECT_EQ(resumed.rheology.omega_mid_blocks.size(), static_cast<std::size_t>(cfg.rheology_stretches));
}

// Equilibrating until steady: small_run's flow is steady (0.1 tau windows
// within 5%) at about 2.9 tau; stopped inside the span of windows that made
// it steady, the resumed run ends its equilibration at the same step as an
// uninterrupted one.
RunConfig until_steady() {
  RunConfig cfg = small_run();
  cfg.equilibrate_time = 4.0;  // the cap
  cfg.sample_time = 0.5;
  cfg.equilibrate_until_steady = true;
  cfg.steady_window = 0.1;
  cfg.steady_tolerance = 0.05;
  cfg.timeseries_interval = 0.05;
  return cfg;
}

TEST(Checkpoint, ResumesTheSteadyTestWhereItStopped) {
  const RunConfig cfg = until_steady();
  const RunResults whole = run_chute(cfg, nullptr, RunControl{});
  ASSERT_TRUE(whole.steady_reached);
  ASSERT_GT(whole.steady_time, 2.2);
  ASSERT_LT(whole.steady_time, 3.9);
  const chute::test_support::TempDir dir;
  // Two windows before: the saved span holds half of those that decide.
  RunControl control = stopped_after(cfg, dir, whole.steady_time - 2 * cfg.steady_window);
  EXPECT_EQ(read_checkpoint(control.checkpoint_path).steady.recent.size(),
            static_cast<std::size_t>(cfg.steady_windows));
  control.stop_after_step = -1;
  const RunResults resumed = resume_chute(cfg, nullptr, control);
  EXPECT_EQ(resumed.steady_time, whole.steady_time);
  expect_identical(whole, resumed);
}

// A checkpoint of a chute that kept only the last window's mean (an
// attribute previous_mean, no recent_means) resumes; its steady test
// starts its span again from that mean, so it can end no earlier.
TEST(Checkpoint, ResumesASteadyTestThatKeptOneWindow) {
  const RunConfig cfg = until_steady();
  const RunResults whole = run_chute(cfg, nullptr, RunControl{});
  const chute::test_support::TempDir dir;
  RunControl control = stopped_after(cfg, dir, 2.0);
  const double last = read_checkpoint(control.checkpoint_path).steady.recent.back();
  {
    const hid_t file = H5Fopen(control.checkpoint_path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    const hid_t g = H5Gopen2(file, "steady", H5P_DEFAULT);
    ASSERT_GE(g, 0);
    EXPECT_GE(H5Ldelete(g, "recent_means", H5P_DEFAULT), 0);
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(g, "previous_mean", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT);
    EXPECT_GE(H5Awrite(a, H5T_NATIVE_DOUBLE, &last), 0);
    H5Aclose(a);
    H5Sclose(space);
    H5Gclose(g);
    H5Fclose(file);
  }
  EXPECT_EQ(read_checkpoint(control.checkpoint_path).steady.recent, std::vector<double>{last});
  control.stop_after_step = -1;
  const RunResults resumed = resume_chute(cfg, nullptr, control);
  EXPECT_FALSE(resumed.interrupted);
  ASSERT_TRUE(resumed.steady_reached);
  EXPECT_GE(resumed.steady_time, whole.steady_time);
}

// Checkpoints on wall time (RunControl::checkpoint_wall_seconds): written
// as the run goes, with the spec asking for none; they change nothing; the
// last one, which a crash would have left, resumes to the same results;
// and 0 writes none.
TEST(Checkpoint, WallClockCheckpointsComeAsTheRunGoesAndChangeNothing) {
  const RunConfig cfg = small_run();
  ASSERT_EQ(cfg.checkpoint_interval, 0.0);
  const RunResults whole = run_chute(cfg, nullptr, RunControl{});

  const chute::test_support::TempDir dir;
  RunControl control;
  control.checkpoint_path = (dir / "checkpoint.h5").string();
  control.spec_json = "{\"test\": 3}";
  control.checkpoint_wall_seconds = 0.02;
  control.progress_interval_seconds = 0.005;
  std::vector<std::int64_t> seen;  // the steps of the checkpoints found at progress reports
  const RunResults with = run_chute(cfg,
                                    [&](const Progress&) {
                                      if (!std::filesystem::exists(control.checkpoint_path)) return;
                                      const std::int64_t step = read_checkpoint(control.checkpoint_path).sim.step;
                                      if (seen.empty() || seen.back() != step) seen.push_back(step);
                                    },
                                    control);
  ASSERT_GE(seen.size(), 2u) << "a 2 tau run of 300 spheres takes longer than 0.04 s";
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_LT(seen.front(), with.steps_equilibrate + with.steps_sample);
  expect_identical(whole, with);

  const std::int64_t left = read_checkpoint(control.checkpoint_path).sim.step;
  EXPECT_GE(left, seen.back());
  const RunResults resumed = resume_chute(cfg, nullptr, control);
  expect_identical(whole, resumed);

  const chute::test_support::TempDir none;
  RunControl off;
  off.checkpoint_path = (none / "checkpoint.h5").string();
  off.spec_json = "{\"test\": 3}";
  run_chute(cfg, nullptr, off);
  EXPECT_FALSE(std::filesystem::exists(off.checkpoint_path)) << "checkpoint_wall_seconds = 0 writes none";
}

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
