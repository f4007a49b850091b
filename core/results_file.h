// results.h5: a run's results as one HDF5 file, written whole or not at all.
//
// Layout (README.md, "Results", documents every dataset and attribute):
//   /             run attributes (version, spec_json, t_col, dt, gamma_n,
//                 steps, interrupted, steady_reached, costs)
//   /timeseries   t, ke_per_particle, vx_mean, n_c
//   /profiles     z, phi, vx, shear_rate, inv_shear_time_star,
//                 granular_temperature, n_c, tau_c_mean_star, sigma_xz,
//                 sigma_zz, stress_measured (slabs x 9), omega
//   /contacts     P(tau_c*) on linear and log bins, per-slab densities;
//                 attributes mean_tau_star, max_tau_star, tau_l_star, n_c,
//                 count, censored, ...
//   /rheology     attributes kappa, kappa_err, beta, beta_err, omega_mid,
//                 h, shear_rate_mid, gdot_tau_l_mid, ...
// Every dataset is float64 with a `units` string attribute.
#pragma once

#include <string>

#include "core/run_results.h"

namespace chute {

// Writes `path + ".tmp"` and renames it onto `path`, so that a reader never
// sees a partial file. On failure removes the temporary file, leaves `path`
// as it was and throws std::runtime_error naming the file and the cause.
void write_results_file(const std::string& path, const RunResults& results,
                        const std::string& spec_json);

// Reads back what write_results_file wrote. Throws std::runtime_error.
RunResults read_results_file(const std::string& path);
// The job spec stored in the file (the `spec_json` attribute).
std::string read_results_spec_json(const std::string& path);

}  // namespace chute
