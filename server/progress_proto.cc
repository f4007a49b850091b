#include "server/progress_proto.h"

#include <algorithm>
#include <cmath>

namespace chute::server {

namespace {

// The logarithmic bins (1e-2 to 1e4 t_col) from the first to the last
// non-empty one: few enough to send, and they show the tail.
void add_nonempty_bins(const std::vector<double>& edges, const std::vector<double>& density,
                       v1::LifetimeHistogram& out) {
  std::size_t first = density.size(), last = 0;
  for (std::size_t i = 0; i < density.size(); ++i)
    if (density[i] > 0.0) {
      first = std::min(first, i);
      last = i + 1;
    }
  if (last <= first || edges.size() != density.size() + 1) return;
  for (std::size_t i = first; i <= last; ++i) out.add_edges(edges[i]);
  for (std::size_t i = first; i < last; ++i) out.add_density(density[i]);
}

}  // namespace

v1::JobProgress to_proto(const Progress& p) {
  v1::JobProgress out;
  out.set_phase(phase_name(p.phase));
  out.set_step(p.step);
  out.set_total_steps(p.total_steps);
  out.set_time_tau(p.time);
  out.set_steps_per_second(p.steps_per_second);
  out.set_eta_seconds(p.eta_seconds);
  out.set_ke_per_particle(p.ke_per_particle);
  out.set_vx_mean(p.vx_mean);
  out.set_n_c(p.n_c);
  out.set_steady(p.steady);
  return out;
}

v1::OmegaEstimate live_omega(const Progress& p) {
  v1::OmegaEstimate out;
  out.set_h_d(p.h);
  out.set_fit_ok(p.fit_ok);
  out.set_omega_mid(p.omega_mid);
  out.set_kappa(p.kappa);
  out.set_beta(p.beta);
  out.set_kappa_err(p.kappa_err);
  out.set_beta_err(p.beta_err);
  out.set_omega_mid_block_err(p.omega_mid_block_err);
  return out;
}

v1::LifetimeHistogram live_histogram(const Progress& p) {
  v1::LifetimeHistogram out;
  out.set_count(p.lifetimes);
  out.set_mean_tau_star(p.mean_tau_star);
  out.set_tau_l_star(p.tau_l_star);
  out.set_n_c(p.n_c);
  add_nonempty_bins(p.log_edges, p.log_density, out);
  return out;
}

v1::OmegaEstimate final_omega(const RunResults& r) {
  v1::OmegaEstimate out;
  out.set_h_d(r.rheology.h);
  out.set_final(true);
  const RheologyFit& fit = r.rheology.fit;
  out.set_fit_ok(fit.ok);
  if (!fit.ok) return out;  // results.h5 keeps the failed fit's values
  out.set_omega_mid(r.rheology.omega_mid);
  out.set_kappa(fit.kappa);
  out.set_beta(fit.beta);
  out.set_kappa_err(fit.kappa_err);
  out.set_beta_err(fit.beta_err);
  // NaN (fewer than two stretches fitted) goes out as 0, as live.
  if (std::isfinite(r.rheology.omega_mid_block_err))
    out.set_omega_mid_block_err(r.rheology.omega_mid_block_err);
  return out;
}

v1::LifetimeHistogram final_histogram(const RunResults& r) {
  v1::LifetimeHistogram out;
  const LifetimeResults& c = r.contacts;
  out.set_count(c.bulk.count);
  out.set_mean_tau_star(c.bulk.mean_tau_star);
  out.set_tau_l_star(c.bulk.tau_l_star);
  out.set_n_c(c.n_c);
  add_nonempty_bins(c.log_edges, c.log_density, out);
  out.set_final(true);
  return out;
}

}  // namespace chute::server
