// jobs/run_in_dir.h: the one lifecycle of a run in its directory, as
// `chute run` and chuted's workers use it. The front ends' own suites run
// it end to end (test_chute_run_cli, test_chute_extend_cli, the daemon's
// crash and recovery suites); here its rules, on a real directory.
#include "jobs/run_in_dir.h"

#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/chute_builder.h"
#include "core/lammps_data.h"
#include "core/results_file.h"
#include "jobs/extend_spec.h"
#include "jobs/job_dir.h"
#include "jobs/job_spec_json.h"
#include "jobs/spec_convert.h"
#include "tests/temp_dir.h"
#include "tests/tiny_spec.h"

namespace {

namespace fs = std::filesystem;
using chute::job::RunStart;
using chute::test_support::TempDir;

void touch(const fs::path& p, const std::string& text = "x") { std::ofstream(p) << text; }

TEST(RunInDir, WhatTheDirectoryHoldsDecidesTheStart) {
  TempDir dir;
  EXPECT_EQ(chute::job::run_start(dir.path(), "{}"), RunStart::kFresh);
  touch(dir / chute::job::kFinalStateFile);  // unreadable: extend_chute says so
  EXPECT_EQ(chute::job::run_start(dir.path(), "{}"), RunStart::kExtend);
  touch(dir / chute::job::kCheckpointFile);  // an extension stopped midway
  EXPECT_EQ(chute::job::run_start(dir.path(), "{}"), RunStart::kResume);
}

// An upload is named relative to its job's directory; it is found there
// whatever the process's working directory.
TEST(RunInDir, StoredJobFindsAnInitialStateInItsDirectory) {
  TempDir dir;
  chute::ChuteGeometry g;
  g.base_length = 5;
  g.base_width = 5;
  g.flowing_particles = 50;
  const chute::ChuteState state = chute::build_chute(g);
  chute::write_lammps_data((dir / chute::job::kInitialStateFile).string(), state.box, state.particles);
  auto spec = chute::test_support::tiny_spec();
  spec.mutable_geometry()->clear_flowing_particles();
  spec.mutable_geometry()->clear_base_length_d();
  spec.mutable_geometry()->clear_base_width_d();
  spec.mutable_geometry()->set_initial_state_lammps_data(chute::job::kInitialStateFile);
  const std::string json = chute::job::job_spec_to_json(spec);
  const chute::job::FilledJob job = chute::job::stored_job(json, dir.path());
  EXPECT_EQ(job.config.initial_state_path, (dir / chute::job::kInitialStateFile).string());
  EXPECT_EQ(job.config.geometry.flowing_particles, 50);
  EXPECT_EQ(job.spec.geometry().initial_state_lammps_data(), chute::job::kInitialStateFile);
}

struct Ran {
  chute::RunResults results;
  std::vector<RunStart> starts;
};

Ran run_in(const fs::path& dir, const std::string& json, const chute::RunConfig& config, bool stop_at_once,
           bool start_over = false, std::string* why = nullptr) {
  std::atomic<bool> stop{stop_at_once};
  Ran ran;
  chute::job::DirRunSettings settings;
  settings.stop = &stop;
  settings.starting = [&](RunStart how) { ran.starts.push_back(how); };
  if (start_over) settings.starting_over = [why](const std::string& w) { *why = w; };
  ran.results = chute::job::run_job_in_dir(config, json, dir, settings);
  return ran;
}

TEST(RunInDir, AStoppedRunResumesAndAFinishedOneKeepsNoCheckpoint) {
  TempDir root;
  const fs::path dir = root / "job";
  const chute::job::FilledJob job = chute::job::fill_job(chute::test_support::tiny_spec());
  const std::string json = chute::job::job_spec_to_json(job.spec);

  const Ran stopped = run_in(dir, json, job.config, true);
  EXPECT_TRUE(stopped.results.interrupted);
  EXPECT_EQ(stopped.starts, std::vector<RunStart>{RunStart::kFresh});
  EXPECT_TRUE(fs::exists(dir / chute::job::kSpecFile));
  EXPECT_TRUE(fs::exists(dir / chute::job::kCheckpointFile));
  EXPECT_FALSE(fs::exists(dir / chute::job::kResultsFile)) << "the daemon's runs write no results when stopped";

  const Ran finished = run_in(dir, json, job.config, false);
  EXPECT_FALSE(finished.results.interrupted);
  EXPECT_EQ(finished.starts, std::vector<RunStart>{RunStart::kResume});
  EXPECT_FALSE(fs::exists(dir / chute::job::kCheckpointFile));
  EXPECT_TRUE(fs::exists(dir / chute::job::kFinalStateFile));
  EXPECT_EQ(chute::read_results_spec_json((dir / chute::job::kResultsFile).string()), json);

  // Killed after the run finished, before the daemon recorded it: its own
  // final state is no start, the run goes again.
  fs::remove(dir / chute::job::kResultsFile);
  const Ran again = run_in(dir, json, job.config, false);
  EXPECT_EQ(again.starts, std::vector<RunStart>{RunStart::kFresh});
  EXPECT_TRUE(fs::exists(dir / chute::job::kResultsFile));

  // Extended: the finished run samples on from its final state.
  const chute::job::FilledJob longer = chute::job::extended_job(json, 0.05, "sample_tau", dir);
  const std::string longer_json = chute::job::job_spec_to_json(longer.spec);
  const Ran extended = run_in(dir, longer_json, longer.config, false);
  EXPECT_EQ(extended.starts, std::vector<RunStart>{RunStart::kExtend});
  EXPECT_EQ(chute::read_results_spec_json((dir / chute::job::kResultsFile).string()), longer_json);
}

TEST(RunInDir, AnUnusableCheckpointFailsTheRunUnlessItMayStartOver) {
  TempDir root;
  const fs::path dir = root / "job";
  const chute::job::FilledJob job = chute::job::fill_job(chute::test_support::tiny_spec());
  const std::string json = chute::job::job_spec_to_json(job.spec);
  fs::create_directories(dir);
  touch(dir / chute::job::kCheckpointFile, "not HDF5");
  EXPECT_ANY_THROW(run_in(dir, json, job.config, false));
  EXPECT_TRUE(fs::exists(dir / chute::job::kCheckpointFile)) << "chute run --resume keeps what it cannot use";

  std::string why;
  const Ran ran = run_in(dir, json, job.config, false, true, &why);
  EXPECT_FALSE(why.empty());
  EXPECT_EQ(ran.starts, (std::vector<RunStart>{RunStart::kResume, RunStart::kFresh}));
  EXPECT_FALSE(ran.results.interrupted);
  EXPECT_TRUE(fs::exists(dir / chute::job::kResultsFile));
  EXPECT_FALSE(fs::exists(dir / chute::job::kCheckpointFile));
}

// Only a checkpoint that cannot be resumed is dropped: a resumed run that
// fails for another reason (here its progress report throws, as a full
// disk or an allocation might) keeps the checkpoint for the next try.
TEST(RunInDir, AResumedRunThatFailsKeepsItsCheckpoint) {
  TempDir root;
  const fs::path dir = root / "job";
  const chute::job::FilledJob job = chute::job::fill_job(chute::test_support::tiny_spec());
  const std::string json = chute::job::job_spec_to_json(job.spec);
  ASSERT_TRUE(run_in(dir, json, job.config, true).results.interrupted);
  ASSERT_TRUE(fs::exists(dir / chute::job::kCheckpointFile));

  std::atomic<bool> stop{false};
  std::string why;
  std::vector<RunStart> starts;
  chute::job::DirRunSettings settings;
  settings.stop = &stop;
  settings.starting = [&](RunStart how) { starts.push_back(how); };
  settings.starting_over = [&](const std::string& w) { why = w; };
  settings.progress = [](const chute::Progress&) { throw std::runtime_error("no space left on device"); };
  EXPECT_THROW(chute::job::run_job_in_dir(job.config, json, dir, settings), std::runtime_error);
  EXPECT_EQ(starts, std::vector<RunStart>{RunStart::kResume}) << "no start over";
  EXPECT_TRUE(why.empty()) << why;
  EXPECT_TRUE(fs::exists(dir / chute::job::kCheckpointFile));
}

}  // namespace
