#include "jobs/job_memory.h"

#include <algorithm>
#include <cmath>

#include "jobs/job_cost.h"

namespace chute::job {

namespace {

// Resident memory per sphere (flowing and base) of a running job, history,
// neighbour list and observers included: 410 B on one thread, 430 on two
// at the 36k-sphere benchmark state, and a peak (VmHWM) of 380-440 B from
// 36k to 323k spheres (chute_bench --scaling; README, "Performance").
// The upper end, rounded up.
constexpr double kMeasuredPerSphere = 440.0;
// Not in that figure: the neighbour list's pair arrays grow by a quarter at
// a time when the pile compacts (core/neighbor_list.cc), a quarter of about
// 7 pairs x (4 + 24 + 8) B per sphere; and a checkpoint's flattened copies
// of positions, velocities, spins, ids and contact histories while it is
// written (core/checkpoint.cc), about 200 B per sphere.
constexpr double kListGrowthPerSphere = 0.25 * 7 * 36;
constexpr double kCheckpointPerSphere = 200.0;
// write_lammps_data formats the whole file in memory, 200 B a sphere
// (core/lammps_data.cc); read_lammps_data holds the parsed atoms beside the
// run's copy while the run starts.
constexpr double kFinalDataPerSphere = 200.0;
constexpr double kInitialStatePerSphere = 200.0;
// Base spheres per d^2 of base: 419 on the benchmark's 20 x 20 d base
// (bench/chute36k.data.gz), rounded up.
constexpr double kBasePerArea = 1.1;
// Flowing spheres per d^3 of pile: a solid fraction of 0.6 at most (dense
// flow is 0.55-0.60), so the pile is at least N / (1.15 Lx Ly) high; twice
// that in slabs, for spheres thrown above the pile (the observers' slabs
// grow to the highest sphere).
constexpr double kPileDensity = 0.6 * 6.0 / 3.141592653589793;
constexpr double kSlabHeadroom = 2.0;
// Per slab: the profile sums (18 doubles, core/profiles.h) in the
// accumulator, in each of the rheology stretches and in the result; the
// lifetime histograms (linear bins to lifetime_linear_max, 60 logarithmic
// bins from 1e-2 to 1e4, core/lifetime_observer.h) in the observer and in
// the result.
constexpr double kProfileSlabBytes = 18 * 8;
constexpr double kLogBins = 60;
// The time series (4 doubles a sample, core/chute_run.cc) in a vector that
// doubles as it grows; and a fixed part: thread stacks, HDF5's and the
// results' buffers, the code.
constexpr double kTimeseriesSampleBytes = 2 * 4 * 8;
constexpr double kFixedBytes = 64.0 * 1024 * 1024;

}  // namespace

JobMemory job_memory(const chute::RunConfig& c) {
  JobMemory m;
  const double area = c.geometry.base_length * c.geometry.base_width;
  const double flowing = static_cast<double>(c.geometry.flowing_particles);
  const double spheres = flowing + std::ceil(kBasePerArea * area);
  const double height = flowing / (kPileDensity * area);
  const double slabs = std::ceil(kSlabHeadroom * height / c.slab_thickness) + 8;
  double per_sphere = kMeasuredPerSphere + kListGrowthPerSphere + kCheckpointPerSphere;
  if (c.write_final_data) per_sphere += kFinalDataPerSphere;
  if (!c.initial_state_path.empty()) per_sphere += kInitialStatePerSphere;
  // The observer rounds the bin width to whole steps (core/lifetime_observer.cc).
  const double quantum = c.effective_dt() / c.contact.collision_time();
  const double width = std::max(1.0, std::round(c.lifetime_bin_width / quantum)) * quantum;
  const double lifetime_bins = std::ceil(c.lifetime_linear_max / width) + kLogBins + 2;
  const double per_slab = kProfileSlabBytes * (2 + c.rheology_stretches) + 2 * 8 * lifetime_bins;
  const auto steps = static_cast<double>(job_cost(c).steps);
  const double samples = std::min(steps * c.effective_dt() / c.timeseries_interval, steps) + 1;
  m.spheres = static_cast<std::int64_t>(spheres);
  m.slabs = static_cast<std::int64_t>(slabs);
  m.bytes = spheres * per_sphere + slabs * per_slab + samples * kTimeseriesSampleBytes + kFixedBytes;
  return m;
}

}  // namespace chute::job
