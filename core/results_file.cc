#include "core/results_file.h"

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "core/hdf5_file.h"

namespace chute {

namespace {

using namespace h5;

void write_contents(const std::string& file_path, const RunResults& r, const std::string& spec_json) {
  Handle file(check(H5Fcreate(file_path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), "create"),
              H5Fclose);
  const hid_t root = file.get();
  write_attribute(root, "chute_version", std::string(CHUTE_VERSION));
  write_attribute(root, "spec_json", spec_json);
  write_attribute(root, "t_col", r.t_col);
  write_attribute(root, "dt", r.dt);
  write_attribute(root, "gamma_n", r.gamma_n);
  write_attribute(root, "steps_equilibrate", r.steps_equilibrate);
  write_attribute(root, "steps_sample", r.steps_sample);
  write_attribute(root, "interrupted", r.interrupted ? 1 : 0);
  write_attribute(root, "base_particles", r.base_particles);
  write_attribute(root, "wall_seconds", r.wall_seconds);
  write_attribute(root, "particle_steps_per_second", r.particle_steps_per_second);
  write_attribute(root, "steady_reached", r.steady_reached ? 1 : 0);
  write_attribute(root, "steady_time", r.steady_time);
  write_attribute(root, "sample_ke_change", r.drift.ke_change);
  write_attribute(root, "sample_vx_mean_change", r.drift.vx_mean_change);
  write_attribute(root, "observer_seconds", r.observer_seconds);
  write_attribute(root, "stepping_seconds", r.stepping_seconds);
  {
    const Handle ts = create_group(root, "timeseries");
    write_dataset(ts.get(), "t", r.timeseries.t, "tau");
    write_dataset(ts.get(), "ke_per_particle", r.timeseries.ke_per_particle, "m g d");
    write_dataset(ts.get(), "vx_mean", r.timeseries.vx_mean, "sqrt(g d)");
    write_dataset(ts.get(), "n_c", r.timeseries.n_c, "contacts per flowing sphere");
  }
  {
    const Handle prof = create_group(root, "profiles");
    write_attribute(prof.get(), "slab_thickness", r.profiles.slab_thickness);
    write_attribute(prof.get(), "samples", r.profiles.samples);
    write_dataset(prof.get(), "z", r.profiles.z, "d");
    write_dataset(prof.get(), "phi", r.profiles.phi, "1");
    write_dataset(prof.get(), "vx", r.profiles.vx, "sqrt(g d)");
    const DepthProfiles& p = r.profiles;
    write_dataset(prof.get(), "shear_rate", p.shear_rate, "1/tau");
    write_dataset(prof.get(), "inv_shear_time_star", p.inv_shear_time_star, "t_col");
    write_dataset(prof.get(), "granular_temperature", p.granular_temperature, "g d");
    write_dataset(prof.get(), "n_c", p.n_c, "contacts per flowing sphere");
    write_dataset(prof.get(), "tau_c_mean_star", p.tau_c_mean_star, "t_col");
    write_dataset(prof.get(), "sigma_xz", p.sigma_xz, "m g / d^2");
    write_dataset(prof.get(), "sigma_zz", p.sigma_zz, "m g / d^2");
    write_matrix(prof.get(), "stress_measured", p.stress_measured, p.z.size(), 9,
                 "m g / d^2; row k = slab k, columns xx xy xz yx yy yz zx zy zz");
    write_dataset(prof.get(), "omega", p.omega, "1");
  }
  {
    const LifetimeResults& c = r.contacts;
    const Handle g = create_group(root, "contacts");
    write_dataset(g.get(), "tau_star_edges", c.linear_edges, "t_col");
    write_dataset(g.get(), "tau_star_density", c.linear_density, "1/t_col");
    write_dataset(g.get(), "tau_star_log_edges", c.log_edges, "t_col");
    write_dataset(g.get(), "tau_star_log_density", c.log_density, "1/t_col");
    write_dataset(g.get(), "slab_z", c.slab_z, "d");
    write_matrix(g.get(), "slab_tau_star_density", c.slab_linear_density, c.slab_z.size(),
                 c.linear_edges.empty() ? 0 : c.linear_edges.size() - 1,
                 "1/t_col; row = birth-depth slab, bins tau_star_edges");
    write_matrix(g.get(), "slab_tau_star_log_density", c.slab_log_density, c.slab_z.size(),
                 c.log_edges.empty() ? 0 : c.log_edges.size() - 1, "1/t_col; row = birth-depth slab");
    write_dataset(g.get(), "slab_count", c.slab_count, "contacts");
    write_dataset(g.get(), "slab_mean_tau_star", c.slab_mean_tau_star, "t_col");
    write_attribute(g.get(), "mean_tau_star", c.bulk.mean_tau_star);
    write_attribute(g.get(), "max_tau_star", c.bulk.max_tau_star);
    write_attribute(g.get(), "tau_l_star", c.bulk.tau_l_star);
    write_attribute(g.get(), "n_c", c.n_c);
    write_attribute(g.get(), "count", c.bulk.count);
    write_attribute(g.get(), "censored", c.censored);
    write_attribute(g.get(), "censored_base", c.censored_base);
    write_attribute(g.get(), "base_count", c.base_count);
    write_attribute(g.get(), "base_mean_tau_star", c.base_mean_tau_star);
    write_attribute(g.get(), "bulk_z_lo", c.bulk_z_lo);
    write_attribute(g.get(), "bulk_z_hi", c.bulk_z_hi);
  }
  {
    const RheologyResults& rh = r.rheology;
    const Handle g = create_group(root, "rheology");
    write_attribute(g.get(), "fit_ok", rh.fit.ok ? 1 : 0);
    write_attribute(g.get(), "kappa", rh.fit.kappa);
    write_attribute(g.get(), "kappa_err", rh.fit.kappa_err);
    write_attribute(g.get(), "beta", rh.fit.beta);
    write_attribute(g.get(), "beta_err", rh.fit.beta_err);
    write_attribute(g.get(), "v0", rh.fit.v0);
    write_attribute(g.get(), "residual_rms", rh.fit.residual_rms);
    write_attribute(g.get(), "fit_z_lo", rh.fit.z_lo);
    write_attribute(g.get(), "fit_z_hi", rh.fit.z_hi);
    write_attribute(g.get(), "omega_mid", rh.omega_mid);
    write_attribute(g.get(), "h", rh.h);
    write_attribute(g.get(), "shear_rate_mid", rh.shear_rate_mid);
    write_attribute(g.get(), "gdot_tau_l_mid", rh.gdot_tau_l_mid);
    write_attribute(g.get(), "omega_mid_block_err", rh.omega_mid_block_err);
    write_dataset(g.get(), "omega_mid_blocks", rh.omega_mid_blocks, "1");
  }
  file.close("close");
}

RunResults read_contents(const std::string& path) {
  const Handle file = open_file(path);
  const hid_t root = file.get();
  RunResults r;
  r.t_col = read_attribute<double>(root, "t_col", H5T_NATIVE_DOUBLE);
  r.dt = read_attribute<double>(root, "dt", H5T_NATIVE_DOUBLE);
  r.gamma_n = read_attribute<double>(root, "gamma_n", H5T_NATIVE_DOUBLE);
  r.steps_equilibrate = read_attribute<std::int64_t>(root, "steps_equilibrate", H5T_NATIVE_INT64);
  r.steps_sample = read_attribute<std::int64_t>(root, "steps_sample", H5T_NATIVE_INT64);
  r.interrupted = read_attribute<int>(root, "interrupted", H5T_NATIVE_INT) != 0;
  r.base_particles = read_attribute<std::int64_t>(root, "base_particles", H5T_NATIVE_INT64);
  r.wall_seconds = read_attribute<double>(root, "wall_seconds", H5T_NATIVE_DOUBLE);
  r.particle_steps_per_second =
      read_attribute<double>(root, "particle_steps_per_second", H5T_NATIVE_DOUBLE);
  // Absent from the files of chutes older than these attributes.
  if (H5Aexists(root, "sample_ke_change") > 0) {
    r.drift.ke_change = read_attribute<double>(root, "sample_ke_change", H5T_NATIVE_DOUBLE);
    r.drift.vx_mean_change = read_attribute<double>(root, "sample_vx_mean_change", H5T_NATIVE_DOUBLE);
  }
  {
    Handle ts(check(H5Gopen2(root, "timeseries", H5P_DEFAULT), "group timeseries"), H5Gclose);
    r.timeseries.t = read_dataset(ts.get(), "t");
    r.timeseries.ke_per_particle = read_dataset(ts.get(), "ke_per_particle");
    r.timeseries.vx_mean = read_dataset(ts.get(), "vx_mean");
    r.timeseries.n_c = read_dataset(ts.get(), "n_c");
  }
  {
    Handle prof(check(H5Gopen2(root, "profiles", H5P_DEFAULT), "group profiles"), H5Gclose);
    r.profiles.slab_thickness = read_attribute<double>(prof.get(), "slab_thickness", H5T_NATIVE_DOUBLE);
    r.profiles.samples = read_attribute<std::int64_t>(prof.get(), "samples", H5T_NATIVE_INT64);
    r.profiles.z = read_dataset(prof.get(), "z");
    r.profiles.phi = read_dataset(prof.get(), "phi");
    r.profiles.vx = read_dataset(prof.get(), "vx");
    // Files from before the physics observers have only z, phi, vx.
    if (H5Lexists(prof.get(), "shear_rate", H5P_DEFAULT) > 0) {
      r.profiles.shear_rate = read_dataset(prof.get(), "shear_rate");
      r.profiles.sigma_xz = read_dataset(prof.get(), "sigma_xz");
      r.profiles.sigma_zz = read_dataset(prof.get(), "sigma_zz");
      r.profiles.stress_measured = read_dataset(prof.get(), "stress_measured");
      r.profiles.n_c = read_dataset(prof.get(), "n_c");
      r.profiles.omega = read_dataset(prof.get(), "omega");
    }
  }
  if (H5Lexists(root, "contacts", H5P_DEFAULT) > 0) {
    const Handle g = open_group(root, "contacts");
    r.contacts.linear_edges = read_dataset(g.get(), "tau_star_edges");
    r.contacts.linear_density = read_dataset(g.get(), "tau_star_density");
    r.contacts.bulk.mean_tau_star = read_attribute<double>(g.get(), "mean_tau_star", H5T_NATIVE_DOUBLE);
    r.contacts.bulk.tau_l_star = read_attribute<double>(g.get(), "tau_l_star", H5T_NATIVE_DOUBLE);
    r.contacts.bulk.count = read_attribute<std::int64_t>(g.get(), "count", H5T_NATIVE_INT64);
    r.contacts.n_c = read_attribute<double>(g.get(), "n_c", H5T_NATIVE_DOUBLE);
  }
  if (H5Lexists(root, "rheology", H5P_DEFAULT) > 0) {
    const Handle g = open_group(root, "rheology");
    r.rheology.fit.kappa = read_attribute<double>(g.get(), "kappa", H5T_NATIVE_DOUBLE);
    r.rheology.fit.beta = read_attribute<double>(g.get(), "beta", H5T_NATIVE_DOUBLE);
    r.rheology.omega_mid = read_attribute<double>(g.get(), "omega_mid", H5T_NATIVE_DOUBLE);
    r.rheology.h = read_attribute<double>(g.get(), "h", H5T_NATIVE_DOUBLE);
    // Files from before the sampling's stretches have neither.
    if (H5Aexists(g.get(), "omega_mid_block_err") > 0)
      r.rheology.omega_mid_block_err =
          read_attribute<double>(g.get(), "omega_mid_block_err", H5T_NATIVE_DOUBLE);
    if (H5Lexists(g.get(), "omega_mid_blocks", H5P_DEFAULT) > 0)
      r.rheology.omega_mid_blocks = read_dataset(g.get(), "omega_mid_blocks");
  }
  return r;
}

}  // namespace

void write_results_file(const std::string& path, const RunResults& results,
                        const std::string& spec_json) {
  h5::write_atomically(path, "results file",
                       [&](const std::string& tmp) { write_contents(tmp, results, spec_json); });
}

RunResults read_results_file(const std::string& path) {
  try {
    const QuietHdf5Errors quiet;
    return read_contents(path);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot read results file " + path + ": " + e.what());
  }
}

std::string read_results_spec_json(const std::string& path) {
  try {
    const QuietHdf5Errors quiet;
    const Handle file = open_file(path);
    return read_string_attribute(file.get(), "spec_json");
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot read results file " + path + ": " + e.what());
  }
}

}  // namespace chute
