// results.h5: a run's results as one HDF5 file, written whole or not at all.
//
// Layout (every dataset 1-D float64 with a `units` string attribute):
//   /                  attributes chute_version, spec_json, t_col (tau),
//                      dt (tau), gamma_n (1/tau), steps_equilibrate,
//                      steps_sample, interrupted (0/1), base_particles,
//                      wall_seconds, particle_steps_per_second
//   /timeseries/{t, ke_per_particle, vx_mean, n_c}
//   /profiles/{z, phi, vx}   attributes slab_thickness (d), samples
#pragma once

#include <string>

#include "core/chute_run.h"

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
