// results.h5: what is written is read back exactly, the file is valid
// HDF5 to other tools, and a failed write leaves nothing behind.
#include "core/results_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "tests/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using chute::RunResults;
using chute::test_support::TempDir;

RunResults known_results() {
  RunResults r;
  r.timeseries.t = {0.0, 0.1, 0.2};
  r.timeseries.ke_per_particle = {1.5, 0.25, 1.0 / 3.0};
  r.timeseries.vx_mean = {0.0, 0.125, 0.5};
  r.timeseries.n_c = {2.0, 2.5, 3.0};
  r.profiles.slab_thickness = 0.75;
  r.profiles.z = {0.375, 1.125, 1.875, 2.625};
  r.profiles.phi = {0.6, 0.58, 0.57, 0.1};
  r.profiles.vx = {0.01, 0.2, 0.4, 0.55};
  r.profiles.samples = 42;
  r.t_col = 4.9714046737217394e-3;
  r.dt = 9.9428093474434787e-05;
  r.gamma_n = 51.427465635858233;
  r.base_particles = 105;
  r.steps_equilibrate = 1000;
  r.steps_sample = 2000;
  r.interrupted = true;
  r.wall_seconds = 12.5;
  r.particle_steps_per_second = 3.25e6;
  r.rheology.omega_mid = 0.75;
  r.rheology.omega_mid_blocks = {0.5, std::numeric_limits<double>::quiet_NaN(), 1.0, 0.625};
  r.rheology.omega_mid_block_err = 0.125;
  r.drift.ke_change = -0.0625;
  r.drift.vx_mean_change = std::numeric_limits<double>::quiet_NaN();
  return r;
}

void expect_equal(const RunResults& a, const RunResults& b) {
  EXPECT_EQ(a.timeseries.t, b.timeseries.t);
  EXPECT_EQ(a.timeseries.ke_per_particle, b.timeseries.ke_per_particle);
  EXPECT_EQ(a.timeseries.vx_mean, b.timeseries.vx_mean);
  EXPECT_EQ(a.timeseries.n_c, b.timeseries.n_c);
  EXPECT_EQ(a.profiles.slab_thickness, b.profiles.slab_thickness);
  EXPECT_EQ(a.profiles.z, b.profiles.z);
  EXPECT_EQ(a.profiles.phi, b.profiles.phi);
  EXPECT_EQ(a.profiles.vx, b.profiles.vx);
  EXPECT_EQ(a.profiles.samples, b.profiles.samples);
  EXPECT_EQ(a.t_col, b.t_col);
  EXPECT_EQ(a.dt, b.dt);
  EXPECT_EQ(a.gamma_n, b.gamma_n);
  EXPECT_EQ(a.base_particles, b.base_particles);
  EXPECT_EQ(a.steps_equilibrate, b.steps_equilibrate);
  EXPECT_EQ(a.steps_sample, b.steps_sample);
  EXPECT_EQ(a.interrupted, b.interrupted);
  EXPECT_EQ(a.rheology.omega_mid, b.rheology.omega_mid);
  // NaN (no fit) reads back as NaN.
  auto same = [](double x, double y) { return x == y || (std::isnan(x) && std::isnan(y)); };
  EXPECT_TRUE(same(a.rheology.omega_mid_block_err, b.rheology.omega_mid_block_err));
  EXPECT_TRUE(same(a.drift.ke_change, b.drift.ke_change));
  EXPECT_TRUE(same(a.drift.vx_mean_change, b.drift.vx_mean_change));
  ASSERT_EQ(a.rheology.omega_mid_blocks.size(), b.rheology.omega_mid_blocks.size());
  for (std::size_t k = 0; k < a.rheology.omega_mid_blocks.size(); ++k)
    EXPECT_TRUE(same(a.rheology.omega_mid_blocks[k], b.rheology.omega_mid_blocks[k]))
        << k << ": " << a.rheology.omega_mid_blocks[k] << " vs " << b.rheology.omega_mid_blocks[k];
  EXPECT_EQ(a.wall_seconds, b.wall_seconds);
  EXPECT_EQ(a.particle_steps_per_second, b.particle_steps_per_second);
}

TEST(ResultsFile, RoundTripsExactly) {
  const TempDir dir;
  const std::string path = (dir / "results.h5").string();
  const RunResults written = known_results();
  chute::write_results_file(path, written, R"({"name": "t\u00e9st"})");
  expect_equal(chute::read_results_file(path), written);
  EXPECT_EQ(chute::read_results_spec_json(path), R"({"name": "t\u00e9st"})");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(ResultsFile, EmptySeriesRoundTrip) {
  // A run stopped before its first profile sample has no profile slabs.
  const TempDir dir;
  const std::string path = (dir / "results.h5").string();
  RunResults written;
  written.timeseries.t = {0.0};
  written.timeseries.ke_per_particle = {0.0};
  written.timeseries.vx_mean = {0.0};
  written.timeseries.n_c = {0.0};
  chute::write_results_file(path, written, "{}");
  expect_equal(chute::read_results_file(path), written);
}

TEST(ResultsFile, ReplacesAnEarlierFile) {
  const TempDir dir;
  const std::string path = (dir / "results.h5").string();
  chute::write_results_file(path, RunResults{}, "{}");
  const RunResults second = known_results();
  chute::write_results_file(path, second, "{}");
  expect_equal(chute::read_results_file(path), second);
}

TEST(ResultsFile, IsValidToH5dump) {
  if (std::system("command -v h5dump > /dev/null 2>&1") != 0) GTEST_SKIP() << "h5dump not installed";
  const TempDir dir;
  const fs::path path = dir / "results.h5";
  chute::write_results_file(path.string(), known_results(), "{}");
  const std::string command =
      "h5dump -H '" + path.string() + "' > '" + (dir / "header.txt").string() + "' 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0);
}

TEST(ResultsFile, UnwritableDestinationThrowsAndLeavesNoTmpFile) {
  const TempDir dir;
  const fs::path path = dir / "no" / "such" / "dir" / "results.h5";
  ::testing::internal::CaptureStderr();
  try {
    chute::write_results_file(path.string(), known_results(), "{}");
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  // The core never prints, HDF5's error stack included.
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_FALSE(fs::exists(path.string() + ".tmp"));
  EXPECT_FALSE(fs::exists(path));
}

TEST(ResultsFile, FailedRenameLeavesNoTmpFile) {
  // A directory in the way: the file is written, the rename fails.
  const TempDir dir;
  const fs::path path = dir / "results.h5";
  fs::create_directories(path / "occupied");
  EXPECT_THROW(chute::write_results_file(path.string(), known_results(), "{}"), std::runtime_error);
  EXPECT_FALSE(fs::exists(path.string() + ".tmp"));
  EXPECT_TRUE(fs::is_directory(path / "occupied"));
}

TEST(ResultsFile, ReadingAMissingFileThrows) {
  const TempDir dir;
  ::testing::internal::CaptureStderr();
  EXPECT_THROW(chute::read_results_file((dir / "missing.h5").string()), std::runtime_error);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

}  // namespace
