// What a chute run hands back: the progress snapshots while it runs and
// the results at the end (time series, depth profiles, contact lifetimes,
// rheology). Plain types only, so that the observers, the results and
// checkpoint files and the front ends can include them without the run
// loop (core/chute_run.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/rheology.h"
#include "core/sampling_drift.h"

namespace chute {

enum class Phase { kEquilibrate, kSample, kDone };

inline const char* phase_name(Phase phase) {
  switch (phase) {
    case Phase::kEquilibrate: return "equilibrate";
    case Phase::kSample: return "sample";
    case Phase::kDone: return "done";
  }
  return "unknown";
}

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

// The lifetimes of a set of contacts (LifetimeObserver::summarize).
struct LifetimeSummary {
  std::int64_t count = 0;     // completed flowing-flowing contacts
  double mean_tau_star = 0.0;
  double max_tau_star = 0.0;  // largest observed
  double tau_l_star = 0.0;    // beyond it P stays below the threshold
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

}  // namespace chute
