// What the run loop leaves besides its results, and what it reports on the
// way: a run stopped and resumed writes the same trajectory, final LAMMPS
// data and final state as one that ran through (the trajectory appended,
// the final state only once finished), and its progress reports come in
// order and end with one report of the finished run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/checkpoint.h"
#include "core/chute_run.h"
#include "temp_dir.h"

namespace chute {
namespace {

namespace fs = std::filesystem;

RunConfig small_run() {
  RunConfig cfg;
  cfg.geometry.base_length = 6.0;
  cfg.geometry.base_width = 6.0;
  cfg.geometry.flowing_particles = 200;
  cfg.angle_deg = 24.0;
  cfg.equilibrate_time = 0.3;
  cfg.sample_time = 0.3;
  cfg.dump_interval = 0.05;
  cfg.write_final_data = true;
  return cfg;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::size_t count_of(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

RunControl outputs_in(const fs::path& dir) {
  RunControl control;
  control.dump_path = (dir / "trajectory.lammpstrj").string();
  control.final_data_path = (dir / "final.data").string();
  control.final_state_path = (dir / "final_state.h5").string();
  return control;
}

TEST(RunOutputs, AStoppedAndResumedRunWritesTheFilesOfOneThatRanThrough) {
  const RunConfig cfg = small_run();
  const test_support::TempDir whole_dir, split_dir;
  const RunResults whole = run_chute(cfg, nullptr, outputs_in(whole_dir.path()));
  ASSERT_FALSE(whole.interrupted);
  const std::int64_t steps = whole.steps_equilibrate + whole.steps_sample;
  const std::int64_t every = std::llround(cfg.dump_interval / whole.dt);
  const std::string trajectory = read_text(whole_dir / "trajectory.lammpstrj");
  EXPECT_EQ(count_of(trajectory, "ITEM: TIMESTEP"), static_cast<std::size_t>(1 + steps / every));

  RunControl control = outputs_in(split_dir.path());
  control.checkpoint_path = (split_dir / "checkpoint.h5").string();
  control.spec_json = "{\"test\": \"outputs\"}";
  control.stop_after_step = whole.steps_equilibrate + whole.steps_sample / 2 + every / 3;
  const RunResults stopped = run_chute(cfg, nullptr, control);
  ASSERT_TRUE(stopped.interrupted);
  EXPECT_EQ(stopped.steps_equilibrate + stopped.steps_sample, control.stop_after_step);
  EXPECT_FALSE(fs::exists(control.final_state_path)) << "a stopped run keeps no final state";
  EXPECT_EQ(read_checkpoint(control.checkpoint_path).sim.step, control.stop_after_step);
  EXPECT_EQ(count_of(read_text(control.dump_path), "ITEM: TIMESTEP"),
            static_cast<std::size_t>(1 + control.stop_after_step / every));

  control.stop_after_step = -1;
  const RunResults resumed = resume_chute(cfg, nullptr, control);
  ASSERT_FALSE(resumed.interrupted);
  EXPECT_EQ(resumed.timeseries.ke_per_particle, whole.timeseries.ke_per_particle);
  EXPECT_EQ(read_text(control.dump_path), trajectory);
  EXPECT_EQ(read_text(control.final_data_path), read_text(whole_dir / "final.data"));
  EXPECT_FALSE(read_text(control.final_data_path).empty());
  const RunCheckpoint final_state = read_checkpoint(control.final_state_path);
  EXPECT_EQ(final_state.sim.step, steps);
  EXPECT_EQ(final_state.sim.step, read_checkpoint(whole_dir / "final_state.h5").sim.step);
}

TEST(RunOutputs, ProgressComesInOrderAndEndsWithTheFinishedRun) {
  RunConfig cfg = small_run();
  cfg.dump_interval = 0.0;
  cfg.write_final_data = false;
  RunControl control;
  control.progress_interval_seconds = 1e-4;
  std::vector<Progress> seen;
  const RunResults res = run_chute(cfg, [&](const Progress& p) { seen.push_back(p); }, control);
  const std::int64_t steps = res.steps_equilibrate + res.steps_sample;
  ASSERT_GE(seen.size(), 3u);
  for (std::size_t k = 1; k < seen.size(); ++k) {
    EXPECT_LE(static_cast<int>(seen[k - 1].phase), static_cast<int>(seen[k].phase)) << "report " << k;
    EXPECT_LE(seen[k - 1].step, seen[k].step) << "report " << k;
  }
  EXPECT_EQ(seen.front().phase, Phase::kEquilibrate);
  int sampling = 0;
  for (const Progress& p : seen) {
    EXPECT_EQ(p.phase == Phase::kDone, &p == &seen.back()) << "one report of the finished run, last";
    if (p.phase != Phase::kSample) continue;
    ++sampling;
    EXPECT_GT(p.step, res.steps_equilibrate);
    EXPECT_EQ(p.total_steps, steps);  // known once sampling began
  }
  EXPECT_GT(sampling, 0);
  EXPECT_EQ(seen.back().step, steps);
  EXPECT_EQ(seen.back().total_steps, steps);
  EXPECT_GT(res.contacts.bulk.count, 0);
  EXPECT_EQ(seen.back().lifetimes, res.contacts.bulk.count);
}

}  // namespace
}  // namespace chute
