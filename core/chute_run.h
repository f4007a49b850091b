// One chute job from start to finish: build the scenario, equilibrate,
// sample, and hand back plain results. `chute run`, the daemon's workers and
// the benchmark all go through here; they differ only in what they do with
// the progress snapshots and the results.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "core/chute_builder.h"
#include "core/contact_params.h"

namespace chute {

struct RunConfig {
  ChuteGeometry geometry;
  ContactParams contact;
  double angle_deg = 23.0;
  double dt = 0.0;  // tau; 0 = automatic, ContactParams::default_dt()
  double equilibrate_time = 0.0;  // tau
  double sample_time = 1.0;       // tau
  double skin = 0.1;              // Verlet-list skin, d
  int threads = 1;
  double timeseries_interval = 0.1;  // tau between time-series samples
  double profile_interval = 0.05;    // tau between profile samples
  double slab_thickness = 1.0;       // d

  // Throws ValidationError naming the job-spec field.
  void validate() const;
  double effective_dt() const { return dt > 0.0 ? dt : contact.default_dt(); }
};

enum class Phase { kEquilibrate, kSample, kDone };
const char* phase_name(Phase phase);

struct Progress {
  Phase phase = Phase::kEquilibrate;
  std::int64_t step = 0;         // steps done, both phases
  std::int64_t total_steps = 0;  // both phases
  double time = 0.0;             // simulated, tau
  double steps_per_second = 0.0;
  double eta_seconds = 0.0;
  double ke_per_particle = 0.0;  // mg d, flowing spheres, translational + rotational
  double vx_mean = 0.0;          // sqrt(g d)
};

struct TimeSeries {
  std::vector<double> t;                // tau
  std::vector<double> ke_per_particle;  // mg d
  std::vector<double> vx_mean;          // sqrt(g d)
  std::vector<double> n_c;              // contacts per flowing sphere
};

// Averages over the sampling phase, one entry per slab of the flowing pile.
struct DepthProfiles {
  double slab_thickness = 1.0;
  std::vector<double> z;    // slab centres, d
  std::vector<double> phi;  // volume fraction of flowing spheres (exact sphere-slab volume)
  std::vector<double> vx;   // mean flow velocity of spheres centred in the slab, sqrt(g d)
  std::int64_t samples = 0;
};

struct RunResults {
  TimeSeries timeseries;
  DepthProfiles profiles;
  double t_col = 0.0;    // tau
  double dt = 0.0;       // tau
  double gamma_n = 0.0;  // 1/tau
  std::int64_t base_particles = 0;
  std::int64_t steps_equilibrate = 0;  // completed
  std::int64_t steps_sample = 0;       // completed
  bool interrupted = false;            // stopped early on request
  double wall_seconds = 0.0;
  double particle_steps_per_second = 0.0;  // flowing spheres x steps / wall time
};

using ProgressCallback = std::function<void(const Progress&)>;

// Runs the job. `progress` is called about every `progress_interval_seconds`
// of wall time and once at the end; `stop` is polled every step and, once
// set, ends the run after the current step with results so far
// (interrupted = true). Throws ValidationError for a bad config.
RunResults run_chute(const RunConfig& config, const ProgressCallback& progress,
                     const std::atomic<bool>& stop, double progress_interval_seconds = 0.5);

}  // namespace chute
