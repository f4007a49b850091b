// `chute run` end to end, through the real binary: a tiny run writes a
// readable results directory; SIGINT stops a long run cleanly with partial
// results; the output directory is protected.
#include <signal.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>

#include "core/chute_builder.h"
#include "core/lammps_data.h"
#include "core/results_file.h"
#include "jobs/job_spec_json.h"
#include "tests/subprocess.h"
#include "tests/temp_dir.h"
#include "tests/tiny_spec.h"

namespace {

namespace fs = std::filesystem;
using chute::test_support::ChildProcess;
using chute::test_support::lines_of;
using chute::test_support::run_process;
using chute::test_support::TempDir;
using chute::test_support::tiny_spec;

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

fs::path write_spec(const TempDir& dir, const chute::v1::JobSpec& spec) {
  const fs::path path = dir / "job.json";
  std::ofstream(path) << chute::job::job_spec_to_json(spec);
  return path;
}

// The first of these with h5py: a pyenv or venv python3 on PATH may lack
// Debian's python3-h5py.
std::optional<std::string> python_with_h5py() {
  for (const char* python : {"python3", "/usr/bin/python3"}) {
    const std::string probe = std::string(python) + " -c 'import h5py' > /dev/null 2>&1";
    if (std::system(probe.c_str()) == 0) return python;
  }
  return std::nullopt;
}

TEST(ChuteRunCli, ASimulationThatBlowsUpFailsWithAReason) {
  // Before the neighbour list refused spheres outside the box, this spec
  // crashed the process (SIGSEGV) at the first list build after it blew up.
  const TempDir dir;
  const auto result = run_process({CHUTE_BIN, "run", write_spec(dir, chute::test_support::blow_up_spec()).string(),
                                   "--out", (dir / "out").string()});
  EXPECT_EQ(result.signal, 0);
  EXPECT_EQ(result.exit_status, 1) << result.err;
  EXPECT_NE(result.err.find("blew up"), std::string::npos) << result.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "results.h5"));
}

TEST(ChuteRunCli, TinyRunWritesSpecAndResults) {
  const TempDir dir;
  const fs::path out = dir / "results" / "tiny";  // parents are created
  auto input = tiny_spec();
  input.mutable_run()->set_sample_tau(0.5);  // a few time-series samples: the drift is known
  const auto result = run_process({CHUTE_BIN, "run", write_spec(dir, input).string(), "--out", out.string()});
  ASSERT_EQ(result.exit_status, 0) << result.err;
  EXPECT_TRUE(result.out.empty()) << result.out;  // stderr only
  ASSERT_TRUE(fs::exists(out / "spec.json"));
  ASSERT_TRUE(fs::exists(out / "results.h5"));
  EXPECT_FALSE(fs::exists(out / "results.h5.tmp"));

  const auto spec = chute::job::parse_job_spec_json(read_text(out / "spec.json"));
  EXPECT_GT(spec.derived().t_col_tau(), 0.0);
  EXPECT_EQ(spec.geometry().seed(), 1u);  // a default, written in

  const chute::RunResults r = chute::read_results_file((out / "results.h5").string());
  EXPECT_FALSE(r.interrupted);
  EXPECT_GT(r.steps_equilibrate, 0);
  EXPECT_GT(r.steps_sample, 0);
  EXPECT_FALSE(r.profiles.phi.empty());
  EXPECT_EQ(chute::read_results_spec_json((out / "results.h5").string()), read_text(out / "spec.json"));
  // The summary says when the flow became steady against when sampling
  // began, as the results file records it.
  const double sample_start = static_cast<double>(r.steps_equilibrate) * r.dt;
  const std::string expected = !r.steady_reached ? "steady state not detected (sampling began at"
                               : r.steady_time <= sample_start + 0.5 * r.dt ? "steady from"
                                                                             : "steady only from";
  EXPECT_NE(result.err.find(expected), std::string::npos) << result.err;
  // And how far the flow crept while it was sampled (checked against numpy below).
  EXPECT_TRUE(std::isfinite(r.drift.ke_change) && std::isfinite(r.drift.vx_mean_change));
  EXPECT_NE(result.err.find("over the sampling the kinetic energy changed"), std::string::npos) << result.err;

  const auto python = python_with_h5py();
  if (!python) GTEST_SKIP() << "no python3 with h5py; the C++ reader passed";
  const std::string command = *python +
                              " -c 'import sys, h5py, numpy; f = h5py.File(sys.argv[1], \"r\"); "
                              "phi = f[\"/profiles/phi\"][:]; assert len(phi) > 0 and phi.max() > 0.1, phi; "
                              "assert f.attrs[\"interrupted\"] == 0; "
                              // The drift attributes against numpy's own least-squares lines.
                              "t = f[\"/timeseries/t\"][:]; "
                              "s = t >= (f.attrs[\"steps_equilibrate\"] - 0.5) * f.attrs[\"dt\"]; "
                              "assert s.sum() >= 3, t\n"
                              "for name, attr in ((\"ke_per_particle\", \"sample_ke_change\"), "
                              "(\"vx_mean\", \"sample_vx_mean_change\")):\n"
                              " y = f[\"/timeseries/\" + name][s]; "
                              "d = numpy.polyfit(t[s], y, 1)[0] * (t[s][-1] - t[s][0]) / y.mean(); "
                              "assert abs(d - f.attrs[attr]) <= 1e-9 * max(1.0, abs(d)), (attr, d, f.attrs[attr])\n"
                              // Per-slab P on the linear bins: one row per slab, each row a
                              // density (integrating to at most 1, the part inside the bins).
                              "c = f[\"/contacts\"]; e = c[\"tau_star_edges\"][:]; "
                              "p = c[\"slab_tau_star_density\"][:]; n = c[\"slab_count\"][:]; "
                              "assert p.shape == (len(c[\"slab_z\"]), len(e) - 1), p.shape; "
                              "m = (p * (e[1:] - e[:-1])).sum(axis=1); "
                              "assert all((m[n > 0] > 0.5) & (m[n > 0] <= 1 + 1e-9)), m' '" +
                              (out / "results.h5").string() + "'";
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
}

TEST(ChuteRunCli, SigintStopsCleanlyWithPartialResults) {
  const TempDir dir;
  auto spec = tiny_spec();
  spec.mutable_geometry()->set_base_length_d(10.0);
  spec.mutable_geometry()->set_base_width_d(10.0);
  spec.mutable_geometry()->set_flowing_particles(1000);
  spec.mutable_run()->set_sample_tau(1000.0);  // hours: it must be stopped
  const fs::path out = dir / "out";
  ChildProcess child({CHUTE_BIN, "run", write_spec(dir, spec).string(), "--out", out.string()});

  // spec.json is written just before the run starts.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!fs::exists(out / "spec.json") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(fs::exists(out / "spec.json"));
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  child.send_signal(SIGINT);

  const auto result = child.wait(60.0);
  ASSERT_FALSE(result.timed_out) << "SIGINT did not stop the run";
  EXPECT_EQ(result.exit_status, 130) << result.err;
  ASSERT_TRUE(fs::exists(out / "results.h5")) << result.err;
  const chute::RunResults r = chute::read_results_file((out / "results.h5").string());
  EXPECT_TRUE(r.interrupted);
  EXPECT_GT(r.steps_equilibrate + r.steps_sample, 0);
  EXPECT_NE(result.err.find("interrupted"), std::string::npos) << result.err;
}

// Ctrl-C at a random moment (or kill -9, after which the last checkpoint on
// wall time is what is left), then --resume: the results equal those of a
// run that was never stopped.
void interrupted_run_resumes_to_the_uninterrupted_results(bool kill9) {
  const TempDir dir;
  auto spec = tiny_spec();
  spec.mutable_geometry()->set_base_length_d(6.0);
  spec.mutable_geometry()->set_base_width_d(6.0);
  spec.mutable_geometry()->set_flowing_particles(300);
  spec.mutable_run()->set_equilibrate_tau(2.0);
  spec.mutable_run()->set_sample_tau(20.0);  // about 3 s: long enough to be caught running
  const fs::path job = write_spec(dir, spec);
  const fs::path whole = dir / "whole", parts = dir / "parts";
  ASSERT_EQ(run_process({CHUTE_BIN, "run", job.string(), "--out", whole.string()}).exit_status, 0);
  EXPECT_FALSE(fs::exists(whole / "checkpoint.h5"));  // finished: nothing to resume

  std::vector<std::string> argv = {CHUTE_BIN, "run", job.string(), "--out", parts.string()};
  if (kill9) argv.insert(argv.end(), {"--checkpoint-wall-minutes", "0.002"});  // 0.12 s
  ChildProcess child(argv);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!fs::exists(parts / "spec.json") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  child.send_signal(kill9 ? SIGKILL : SIGINT);
  const auto stopped = child.wait(60.0);
  if (kill9) {
    ASSERT_EQ(stopped.signal, SIGKILL) << stopped.err;
    ASSERT_FALSE(fs::exists(parts / "results.h5"));
  } else {
    ASSERT_EQ(stopped.exit_status, 130) << stopped.err;
    EXPECT_NE(stopped.err.find("--resume"), std::string::npos) << stopped.err;
  }
  ASSERT_TRUE(fs::exists(parts / "checkpoint.h5"));

  const auto resumed = run_process({CHUTE_BIN, "run", "--resume", parts.string()});
  ASSERT_EQ(resumed.exit_status, 0) << resumed.err;
  EXPECT_FALSE(fs::exists(parts / "checkpoint.h5"));
  const chute::RunResults a = chute::read_results_file((whole / "results.h5").string());
  const chute::RunResults b = chute::read_results_file((parts / "results.h5").string());
  EXPECT_FALSE(b.interrupted);
  EXPECT_EQ(a.steps_sample, b.steps_sample);
  EXPECT_EQ(a.timeseries.ke_per_particle, b.timeseries.ke_per_particle);
  EXPECT_EQ(a.profiles.phi, b.profiles.phi);
  EXPECT_EQ(a.profiles.vx, b.profiles.vx);
  EXPECT_EQ(a.profiles.stress_measured, b.profiles.stress_measured);
  EXPECT_EQ(a.contacts.linear_density, b.contacts.linear_density);
  EXPECT_EQ(a.contacts.bulk.mean_tau_star, b.contacts.bulk.mean_tau_star);
  EXPECT_EQ(a.rheology.fit.kappa, b.rheology.fit.kappa);

  // Nothing left to resume now; a second resume is refused cleanly.
  const auto again = run_process({CHUTE_BIN, "run", "--resume", parts.string()});
  EXPECT_EQ(again.exit_status, 2);
  EXPECT_EQ(lines_of(again.err).size(), 1u) << again.err;
}

TEST(ChuteRunCli, InterruptedRunResumesToTheUninterruptedResults) {
  interrupted_run_resumes_to_the_uninterrupted_results(false);
}

TEST(ChuteRunCli, KilledRunResumesFromItsWallClockCheckpoint) {
  interrupted_run_resumes_to_the_uninterrupted_results(true);
}

TEST(ChuteRunCli, ABadCheckpointIntervalIsRefusedNamingTheFlag) {
  const TempDir dir;
  const auto r = run_process({CHUTE_BIN, "run", write_spec(dir, tiny_spec()).string(), "--out",
                              (dir / "out").string(), "--checkpoint-wall-minutes", "-1"});
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_EQ(lines_of(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("--checkpoint-wall-minutes -1: expected a number of minutes >= 0"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

// A job that starts from a LAMMPS data file (relative to the spec), writes
// a trajectory and its final state for LAMMPS and OVITO.
TEST(ChuteRunCli, StartsFromLammpsDataAndWritesDumpsAndFinalData) {
  const TempDir dir;
  chute::ChuteGeometry g;
  g.base_length = 6.0;
  g.base_width = 5.0;
  g.flowing_particles = 150;
  const chute::ChuteState state = chute::build_chute(g);
  chute::write_lammps_data((dir / "start.data").string(), state.box, state.particles);

  auto spec = tiny_spec();
  spec.mutable_geometry()->Clear();
  spec.mutable_geometry()->set_initial_state_lammps_data("start.data");
  spec.mutable_output()->set_dump_interval_tau(0.01);
  spec.mutable_output()->set_write_final_lammps_data(true);
  const fs::path out = dir / "out";
  const auto result = run_process({CHUTE_BIN, "run", write_spec(dir, spec).string(), "--out", out.string()});
  ASSERT_EQ(result.exit_status, 0) << result.err;

  const auto stored = chute::job::parse_job_spec_json(read_text(out / "spec.json"));
  EXPECT_EQ(stored.geometry().flowing_particles(), 150);
  EXPECT_EQ(stored.geometry().base_width_d(), 5.0);
  EXPECT_EQ(fs::path(stored.geometry().initial_state_lammps_data()), fs::canonical(dir / "start.data"));

  // One snapshot at the start and one every round(0.01 tau / dt) steps.
  const double dt = stored.derived().dt_tau();
  const long long steps = 2 * std::llround(0.05 / dt), every = std::llround(0.01 / dt);
  const std::string dump = read_text(out / "trajectory.lammpstrj");
  std::size_t snapshots = 0;
  for (std::size_t at = dump.find("ITEM: TIMESTEP"); at != std::string::npos; at = dump.find("ITEM: TIMESTEP", at + 1))
    ++snapshots;
  EXPECT_EQ(snapshots, static_cast<std::size_t>(1 + steps / every));
  EXPECT_GE(snapshots, 10u);
  const chute::LammpsData final_state = chute::read_lammps_data((out / "final.data").string());
  EXPECT_EQ(final_state.particles.flowing_count(), 150u);
  EXPECT_EQ(final_state.particles.size(), state.particles.size());

  // A spec that contradicts its file is refused, naming the field.
  spec.mutable_geometry()->set_flowing_particles(151);
  const auto bad = run_process({CHUTE_BIN, "run", write_spec(dir, spec).string(), "--out", (dir / "bad").string()});
  EXPECT_EQ(bad.exit_status, 2);
  EXPECT_NE(bad.err.find("geometry.flowing_particles"), std::string::npos) << bad.err;
  EXPECT_EQ(lines_of(bad.err).size(), 1u) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad"));
}

TEST(ChuteRunCli, NonEmptyOutDirIsRefusedAndLeftAlone) {
  const TempDir dir;
  const fs::path out = dir / "out";
  fs::create_directories(out);
  std::ofstream(out / "notes.txt") << "mine";
  const fs::path spec = write_spec(dir, tiny_spec());
  for (bool force : {false, true}) {
    std::vector<std::string> argv = {CHUTE_BIN, "run", spec.string(), "--out", out.string()};
    if (force) argv.push_back("--force");  // only replaces chute's own files
    const auto result = run_process(argv);
    EXPECT_EQ(result.exit_status, 2) << result.err;
    EXPECT_EQ(lines_of(result.err).size(), 1u) << result.err;
    EXPECT_EQ(read_text(out / "notes.txt"), "mine");
    EXPECT_FALSE(fs::exists(out / "spec.json"));
  }
}

TEST(ChuteRunCli, ForceReplacesAnEarlierRun) {
  const TempDir dir;
  const fs::path out = dir / "out";
  auto spec = tiny_spec();
  const std::vector<std::string> argv = {CHUTE_BIN, "run", write_spec(dir, spec).string(), "--out",
                                         out.string()};
  ASSERT_EQ(run_process(argv).exit_status, 0);
  EXPECT_EQ(run_process(argv).exit_status, 2);  // exists, no --force

  auto forced = argv;
  forced.push_back("--force");
  forced.push_back("--threads");
  forced.push_back("2");
  const auto result = run_process(forced);
  ASSERT_EQ(result.exit_status, 0) << result.err;
  EXPECT_EQ(chute::job::parse_job_spec_json(read_text(out / "spec.json")).run().threads(), 2);
}

}  // namespace
