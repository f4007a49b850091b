// `chute run --extend`, through the real binary: a finished run sampled
// on for T more gives, bit for bit, the results of one run asked for the
// longer sampling from the start; what cannot be extended is refused.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/checkpoint.h"
#include "core/results_file.h"
#include "jobs/job_spec_json.h"
#include "tests/same_results.h"
#include "tests/subprocess.h"
#include "tests/test_files.h"
#include "tests/temp_dir.h"
#include "tests/tiny_spec.h"

namespace {

namespace fs = std::filesystem;
using chute::test_support::expect_same_results;
using chute::test_support::lines_of;
using chute::test_support::read_text;
using chute::test_support::write_spec;
using chute::test_support::run_process;
using chute::test_support::same;
using chute::test_support::TempDir;
using chute::test_support::tiny_spec;

chute::v1::JobSpec extend_spec(double sample_tau) {
  auto spec = tiny_spec();
  spec.mutable_geometry()->set_base_length_d(6.0);
  spec.mutable_geometry()->set_base_width_d(6.0);
  spec.mutable_geometry()->set_flowing_particles(300);
  spec.mutable_run()->set_equilibrate_tau(0.5);
  spec.mutable_run()->set_sample_tau(sample_tau);
  spec.mutable_output()->set_dump_interval_tau(0.05);
  spec.mutable_output()->set_write_final_lammps_data(true);
  return spec;
}

TEST(ChuteExtendCli, AnExtendedRunEqualsOneThatSampledAsLongFromTheStart) {
  const TempDir dir;
  const fs::path whole = dir / "whole", part = dir / "part";
  const auto w = run_process({CHUTE_BIN, "run", write_spec(dir / "whole.json", extend_spec(1.25)).string(),
                              "--out", whole.string()});
  ASSERT_EQ(w.exit_status, 0) << w.err;
  const auto p = run_process({CHUTE_BIN, "run", write_spec(dir / "part.json", extend_spec(0.5)).string(),
                              "--out", part.string()});
  ASSERT_EQ(p.exit_status, 0) << p.err;
  ASSERT_TRUE(fs::exists(part / "final_state.h5"));
  EXPECT_FALSE(fs::exists(part / "checkpoint.h5"));

  // In two steps: the extension can itself be extended.
  for (const char* more : {"0.25", "0.5"}) {
    const auto e = run_process({CHUTE_BIN, "run", "--extend", part.string(), "--sample-tau", more});
    ASSERT_EQ(e.exit_status, 0) << e.err;
  }
  EXPECT_FALSE(fs::exists(part / "checkpoint.h5"));
  // The spec records the whole sampling; the files equal the long run's.
  EXPECT_EQ(read_text(part / "spec.json"), read_text(whole / "spec.json"));
  // (Not EXPECT_EQ: a failure would print megabytes.)
  EXPECT_TRUE(read_text(part / "final.data") == read_text(whole / "final.data"));
  EXPECT_TRUE(read_text(part / "trajectory.lammpstrj") == read_text(whole / "trajectory.lammpstrj"));
  const chute::RunResults a = chute::read_results_file((whole / "results.h5").string());
  const chute::RunResults b = chute::read_results_file((part / "results.h5").string());
  EXPECT_GT(a.contacts.bulk.count, 0);
  expect_same_results(a, b);
  // The stretches are laid over the last extension alone.
  EXPECT_EQ(b.rheology.omega_mid_blocks.size(), a.rheology.omega_mid_blocks.size());
}

// The extension goes on from the kept state, not from the start (a rerun
// with the longer sampling would give the same results): a sphere nudged
// in final_state.h5 changes what follows.
TEST(ChuteExtendCli, TheExtensionGoesOnFromTheKeptFinalState) {
  const TempDir dir;
  const fs::path whole = dir / "whole", part = dir / "part";
  ASSERT_EQ(run_process({CHUTE_BIN, "run", write_spec(dir / "whole.json", extend_spec(1.0)).string(), "--out",
                         whole.string()})
                .exit_status,
            0);
  ASSERT_EQ(run_process({CHUTE_BIN, "run", write_spec(dir / "part.json", extend_spec(0.5)).string(), "--out",
                         part.string()})
                .exit_status,
            0);
  const std::string state = (part / "final_state.h5").string();
  chute::RunCheckpoint cp = chute::read_checkpoint(state);
  for (std::size_t i = 0; i < cp.sim.particles.size(); ++i)
    if (!cp.sim.particles.frozen[i]) {
      cp.sim.particles.v[i].x += 1e-3;
      break;
    }
  chute::write_checkpoint(state, cp);
  const auto e = run_process({CHUTE_BIN, "run", "--extend", part.string(), "--sample-tau", "0.5"});
  ASSERT_EQ(e.exit_status, 0) << e.err;
  const chute::RunResults a = chute::read_results_file((whole / "results.h5").string());
  const chute::RunResults b = chute::read_results_file((part / "results.h5").string());
  ASSERT_EQ(a.timeseries.ke_per_particle.size(), b.timeseries.ke_per_particle.size());
  EXPECT_FALSE(same(a.timeseries.ke_per_particle, b.timeseries.ke_per_particle));
  // Before the extension the two agree to the bit.
  const std::size_t before = a.timeseries.ke_per_particle.size() / 2;
  EXPECT_TRUE(std::memcmp(a.timeseries.ke_per_particle.data(), b.timeseries.ke_per_particle.data(),
                          before * sizeof(double)) == 0);
}

TEST(ChuteExtendCli, WhatCannotBeExtendedIsRefusedInOneLine) {
  const TempDir dir;
  const fs::path out = dir / "out";
  ASSERT_EQ(run_process({CHUTE_BIN, "run", write_spec(dir / "job.json", tiny_spec()).string(), "--out",
                         out.string()})
                .exit_status,
            0);
  const std::string spec_before = read_text(out / "spec.json");
  struct Case {
    std::vector<std::string> args;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {{"--extend", out.string(), "--sample-tau", "0"}, "--sample-tau 0: expected a time in tau > 0"},
      {{"--extend", out.string(), "--sample-tau", "nan"}, "--sample-tau nan: expected"},
      {{"--extend", out.string()}, "needs --sample-tau"},
      {{"--sample-tau", "1"}, "--sample-tau goes with --extend"},
      {{"--extend", out.string(), "--sample-tau", "1", "--threads", "2"}, "takes no"},
      {{"--extend", (dir / "nothing").string(), "--sample-tau", "1"}, "no final_state.h5"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> argv = {CHUTE_BIN, "run"};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    const auto r = run_process(argv);
    EXPECT_EQ(r.exit_status, 2) << c.expected << ": " << r.err;
    EXPECT_EQ(lines_of(r.err).size(), 1u) << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << r.err;
  }
  // An unfinished run is resumed, not extended.
  std::ofstream(out / "checkpoint.h5") << "x";
  const auto r = run_process({CHUTE_BIN, "run", "--extend", out.string(), "--sample-tau", "1"});
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_NE(r.err.find("--resume"), std::string::npos) << r.err;
  EXPECT_EQ(read_text(out / "spec.json"), spec_before);
}

}  // namespace
