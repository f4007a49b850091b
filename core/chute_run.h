// One chute job from start to finish: build the scenario, equilibrate,
// sample, and hand back plain results. `chute run`, the daemon's workers and
// the benchmark all go through here; they differ only in what they do with
// the progress snapshots and the results.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "core/chute_builder.h"
#include "core/contact_params.h"
#include "core/lifetime_observer.h"
#include "core/rheology.h"
#include "core/sampling_drift.h"

namespace chute {

struct RunConfig {
  ChuteGeometry geometry;
  // Start from this LAMMPS data file instead of building the chute; the
  // geometry must then describe it (box and flowing count).
  std::string initial_state_path;
  int frozen_type = 2;  // atom type of the base in that file
  ContactParams contact;
  double angle_deg = 23.0;
  double dt = 0.0;  // tau; 0 = automatic, ContactParams::default_dt()
  double equilibrate_time = 0.0;  // tau; with equilibrate_until_steady, the cap
  double sample_time = 1.0;       // tau
  // Stop equilibrating once the kinetic energy is steady (the means of the
  // last steady_windows windows within steady_tolerance of each other), or
  // at equilibrate_time.
  bool equilibrate_until_steady = false;
  double steady_window = 5.0;      // tau per kinetic-energy window
  double steady_tolerance = 0.01;  // relative
  int steady_windows = 4;          // consecutive windows that must agree (SteadyStateDetector)
  double skin = 0.1;              // Verlet-list skin, d
  int threads = 1;
  double timeseries_interval = 0.1;  // tau between time-series samples
  double profile_interval = 0.05;    // tau between profile samples
  double slab_thickness = 1.0;       // d
  // The bulk, as fractions of the pile height h: lifetimes and the fit.
  double bulk_lo = 0.2, bulk_hi = 0.8;
  double lifetime_bin_width = 0.05;   // linear bins of tau_c*
  double lifetime_linear_max = 100.0; // beyond: logarithmic bins only
  double tau_l_threshold = 1e-3;      // density below which the tail counts as ended
  int rheology_stretches = 4;         // of the sampling, refitted for Omega's error
  // Simulated time between checkpoints (when the run has a checkpoint
  // path); 0: only when the run is stopped.
  double checkpoint_interval = 0.0;   // tau
  double dump_interval = 0.0;         // tau between trajectory snapshots; 0: none
  bool write_final_data = false;      // the final state as a LAMMPS data file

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
  double n_c = 0.0;              // contacts per flowing sphere, now
  bool steady = false;           // the kinetic energy has been found steady
  // Live statistics of the sampling so far (zero before sampling starts).
  std::int64_t lifetimes = 0;    // completed bulk contacts
  double mean_tau_star = 0.0, tau_l_star = 0.0;
  double h = 0.0, omega_mid = 0.0, kappa = 0.0, beta = 0.0;
  // The fit so far; while it cannot tell the two terms apart (fit_ok
  // false: too few slabs, or a law linear in gdot) its values are 0.
  bool fit_ok = false;
  double kappa_err = 0.0, beta_err = 0.0;  // standard errors
  double omega_mid_block_err = 0.0;  // from the sampling's stretches; 0: fewer than two fitted
  // The bulk P(tau_c*) so far on the logarithmic bins (as results.h5's
  // /contacts/tau_star_log_*), so that a watcher sees the tail grow.
  std::vector<double> log_edges, log_density;
};

struct TimeSeries {
  std::vector<double> t;                // tau
  std::vector<double> ke_per_particle;  // mg d
  std::vector<double> vx_mean;          // sqrt(g d)
  std::vector<double> n_c;              // contacts per flowing sphere
};

// Averages over the sampling phase, one entry per slab of the flowing pile.
// Stresses are compressive-positive, in mg/d^2.
struct DepthProfiles {
  double slab_thickness = 1.0;
  std::vector<double> z;    // slab centres, d
  std::vector<double> phi;  // volume fraction of flowing spheres (exact sphere-slab volume)
  std::vector<double> vx;   // mean flow velocity of spheres centred in the slab, sqrt(g d)
  std::vector<double> shear_rate;            // d vx / dz, 1/tau
  std::vector<double> inv_shear_time_star;   // (1 / shear rate) / t_col
  std::vector<double> granular_temperature;  // <|v - <v>|^2> / 3, g d
  std::vector<double> n_c;                   // contacts per flowing sphere centred in the slab
  std::vector<double> tau_c_mean_star;       // mean lifetime of contacts born in the slab
  std::vector<double> sigma_xz;  // rho_p g sin(theta) * integral_z^inf phi: weight above
  std::vector<double> sigma_zz;  // rho_p g cos(theta) * integral_z^inf phi
  // Measured kinetic + contact stress, 9 per slab (row-major s_ab):
  // (1/V) [sum m v'_a v'_b + sum over contacts r_ij,a F_ij,b], the contact
  // part shared among slabs by the length of the branch vector in each.
  std::vector<double> stress_measured;
  std::vector<double> omega;  // beta / (kappa * shear rate), from the rheology fit
  std::int64_t samples = 0;
  // Index of z[0] among the accumulator's slabs (from z = -1 d upward); the
  // lifetime slabs use the same grid.
  std::size_t first_slab = 0;
};

// P(tau_c*) over the bulk, per-slab summaries, and the counts around them.
struct LifetimeResults {
  std::vector<double> linear_edges, linear_density;  // bulk
  std::vector<double> log_edges, log_density;        // bulk
  std::vector<double> slab_z;                        // centres of the birth-depth slabs
  std::vector<double> slab_linear_density;           // slabs x linear bins, row-major
  std::vector<double> slab_log_density;              // slabs x log bins, row-major
  std::vector<double> slab_count, slab_mean_tau_star;
  LifetimeSummary bulk;
  double bulk_z_lo = 0.0, bulk_z_hi = 0.0;
  std::int64_t censored = 0, censored_base = 0;
  std::int64_t base_count = 0;
  double base_mean_tau_star = 0.0;
  double n_c = 0.0;  // contacts per flowing sphere, sampling average
};

struct RheologyResults {
  RheologyFit fit;
  double h = 0.0;               // pile height, d above z = 0
  double omega_mid = 0.0;       // Omega(h/2)
  double shear_rate_mid = 0.0;  // gdot(h/2) from the fitted law, 1/tau
  double gdot_tau_l_mid = 0.0;  // gdot(h/2) * tau_l (tau_l in tau)
  // Omega(h/2) of the same fit to each of RunConfig::rheology_stretches
  // consecutive stretches of the sampling (NaN where a stretch has no
  // fit), and the standard error of Omega(h/2) they give: their standard
  // deviation over sqrt(stretches fitted); NaN with fewer than two fits.
  // The fit's own errors assume independent slabs and leave out how the
  // flow wanders in time.
  std::vector<double> omega_mid_blocks;
  double omega_mid_block_err = std::numeric_limits<double>::quiet_NaN();
};

struct RunResults {
  TimeSeries timeseries;
  DepthProfiles profiles;
  LifetimeResults contacts;
  RheologyResults rheology;
  bool steady_reached = false;
  double steady_time = -1.0;  // tau; -1 if never
  SamplingDrift drift;        // of the kinetic energy and mean vx while sampling
  double observer_seconds = 0.0;   // wall time in the sampling observers
  double stepping_seconds = 0.0;   // wall time in Simulation::step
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

// How a run is driven, as opposed to what it computes.
struct RunControl {
  // Polled every step; once set, the run ends after the current step with
  // the results so far (interrupted = true) and, with a checkpoint path,
  // writes a checkpoint first.
  const std::atomic<bool>* stop = nullptr;
  double progress_interval_seconds = 0.5;  // wall time between progress calls
  std::string checkpoint_path;             // empty: no checkpoints
  // With a checkpoint path, also checkpoint once this much wall time has
  // passed since the last checkpoint (or the start), whatever the spec's
  // simulated interval: a crash then loses at most this much work, also in
  // stiff runs whose tau takes hours. 0: no such checkpoints. Where a run
  // checkpoints does not change its results (the checkpoints are exact).
  double checkpoint_wall_seconds = 0.0;
  std::string spec_json;                   // kept in checkpoints; a resume must match it
  std::int64_t stop_after_step = -1;       // for tests: stop as if asked after this step
  // Where the trajectory (config.dump_interval > 0) and the final LAMMPS
  // data file (config.write_final_data) go; empty: not written.
  std::string dump_path;
  std::string final_data_path;
  // Where a run that finishes (not interrupted) keeps its exact final state,
  // a checkpoint that extend_chute() continues from; empty: not kept.
  std::string final_state_path;
};

// Runs the job. `progress` is called about every progress interval and
// once at the end. Throws ValidationError for a bad config and
// std::runtime_error when a checkpoint cannot be written.
RunResults run_chute(const RunConfig& config, const ProgressCallback& progress,
                     const RunControl& control);
// Continues the run saved in control.checkpoint_path. The results equal
// those of an uninterrupted run bit for bit (wall times aside). Throws
// std::runtime_error when the checkpoint is unreadable or belongs to
// another job (its spec_json differs from control.spec_json).
RunResults resume_chute(const RunConfig& config, const ProgressCallback& progress,
                        const RunControl& control);

// Continues the finished run whose final state (RunControl::final_state_path
// of that run) is at `final_state_path`, under `config`, which must be that
// run's with a longer run.sample_tau (the caller checks the rest of the spec:
// the checkpoint's spec_json is that run's). The sampling goes on from the
// exact final state, contact history included, and its statistics are added
// to, so the results equal bit for bit (wall times aside) those of one run
// asked for the longer sampling from the start; only the rheology's
// stretches (omega_mid_blocks) are laid over the extension alone. Throws
// ValidationError (run.sample_tau) when config samples no longer than the
// run did, and std::runtime_error when the state is unreadable or not a
// finished run's.
RunResults extend_chute(const RunConfig& config, const ProgressCallback& progress,
                        const RunControl& control, const std::string& final_state_path);

// The same without checkpoints.
RunResults run_chute(const RunConfig& config, const ProgressCallback& progress,
                     const std::atomic<bool>& stop, double progress_interval_seconds = 0.5);

}  // namespace chute
