#include "core/chute_observers.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace chute {

namespace {
// Linear interpolation of y(x) at x0 on increasing x (clamped at the ends).
double interpolate(const std::vector<double>& x, const std::vector<double>& y, double x0) {
  if (x.empty()) return 0.0;
  if (x0 <= x.front()) return y.front();
  for (std::size_t k = 1; k < x.size(); ++k)
    if (x0 <= x[k]) {
      const double f = (x0 - x[k - 1]) / (x[k] - x[k - 1]);
      return y[k - 1] + f * (y[k] - y[k - 1]);
    }
  return y.back();
}

// The weight stress at half the pile height, where Omega is quoted.
double sigma_xz_mid(const DepthProfiles& prof, double h) { return interpolate(prof.z, prof.sigma_xz, 0.5 * h); }
}  // namespace

ChuteObservers::ChuteObservers(const RunConfig& config, const Box& box, double t_col, double dt)
    : config_(config),
      t_col_(t_col),
      dt_(dt),
      profile_every_(std::max<std::int64_t>(1, std::llround(config.profile_interval / dt))),
      profiles_(box, config.slab_thickness),
      sample_steps_(std::max<std::int64_t>(1, std::llround(config.sample_time / dt))),
      block_profiles_(static_cast<std::size_t>(config.rheology_stretches),
                      ProfileAccumulator(box, config.slab_thickness)),
      lifetimes_(t_col, dt, config.slab_thickness, profiles_.z_origin(), config.lifetime_linear_max,
                 config.lifetime_bin_width),
      box_(box) {}

void ChuteObservers::start(Simulation& sim) {
  start_step_ = sim.step_count();
  // Contacts born in the next step are stamped start_step_ + 1.
  lifetimes_.start(start_step_ + 1);
  sim.set_record_contact_events(true);
}

ChuteObservers::State ChuteObservers::state() const {
  State s;
  s.start_step = start_step_;
  s.profile_samples = profiles_.samples();
  s.profile_sums = profiles_.sums();
  for (const ProfileAccumulator& b : block_profiles_) {
    s.block_samples.push_back(b.samples());
    s.block_sums.push_back(b.sums());
  }
  s.lifetimes = lifetimes_.state();
  s.n_c_sum = n_c_sum_;
  s.n_c_samples = n_c_samples_;
  if (stretch_start_ >= 0) {
    s.stretch_start = stretch_start_;
    s.stretch_steps = sample_steps_;
  }
  return s;
}

void ChuteObservers::restart_stretches(std::int64_t from_step, std::int64_t steps) {
  stretch_start_ = from_step;
  sample_steps_ = std::max<std::int64_t>(1, steps);
  for (ProfileAccumulator& b : block_profiles_) b = ProfileAccumulator(box_, config_.slab_thickness);
}

void ChuteObservers::restore(const State& s, Simulation& sim) {
  start_step_ = s.start_step;
  profiles_.restore(s.profile_sums, s.profile_samples);
  // A checkpoint without stretches (an older chute's) resumes without them:
  // their fits then cover only what is sampled from here on.
  for (std::size_t b = 0; b < block_profiles_.size() && b < s.block_sums.size(); ++b)
    block_profiles_[b].restore(s.block_sums[b], s.block_samples[b]);
  lifetimes_.restore(s.lifetimes);
  n_c_sum_ = s.n_c_sum;
  n_c_samples_ = s.n_c_samples;
  if (s.stretch_start >= 0) {
    stretch_start_ = s.stretch_start;
    sample_steps_ = s.stretch_steps;
  }
  sim.set_record_contact_events(true);
}

void ChuteObservers::after_step(const Simulation& sim, ThreadTeam* team) {
  lifetimes_.record(sim.ended_contacts(), team);
  if ((sim.step_count() - start_step_) % profile_every_ != 0) return;
  sample_profiles(sim, team, block_profiles_[block_of(sim.step_count())]);
  const PairStats& c = sim.contacts();
  n_c_sum_ += static_cast<double>(2 * c.flowing_contacts + c.base_contacts) /
              static_cast<double>(config_.geometry.flowing_particles);
  ++n_c_samples_;
}

int ChuteObservers::sample_parts(std::size_t n) {
  // Parts of about 1000 spheres, at most 64: enough for the threads to
  // share them out, few enough that merging them stays cheap.
  constexpr std::size_t kSpheres = 1024, kMaxParts = 64;
  return static_cast<int>(std::clamp<std::size_t>((n + kSpheres - 1) / kSpheres, 1, kMaxParts));
}

void ChuteObservers::sample_profiles(const Simulation& sim, ThreadTeam* team, ProfileAccumulator& block) {
  const Particles& p = sim.particles();
  const std::size_t n = p.size();
  const int parts = sample_parts(n);
  if (parts_.size() != static_cast<std::size_t>(parts))
    parts_.assign(static_cast<std::size_t>(parts), ProfileAccumulator(box_, config_.slab_thickness, profiles_.z_origin()));
  // Contacts streamed, not stored: a copy of every contact force would
  // cost more memory than the contact histories.
  auto fill = [&](int c) {
    const std::size_t b = n * static_cast<std::size_t>(c) / static_cast<std::size_t>(parts);
    const std::size_t e = n * static_cast<std::size_t>(c + 1) / static_cast<std::size_t>(parts);
    ProfileAccumulator& part = parts_[static_cast<std::size_t>(c)];
    part.clear_sums();
    part.sample_particles(p, b, e);
    sim.for_each_contact_force(b, e, [&](const PairForces::ContactForce& f) { part.add_contact(p, f); });
  };
  std::size_t slabs = 0;
  if (team) {
    team->run_chunks(parts, fill);
  } else {
    for (int c = 0; c < parts; ++c) fill(c);
  }
  for (const ProfileAccumulator& part : parts_) slabs = std::max(slabs, part.slab_end());
  profiles_.reserve_slabs(slabs);
  block.reserve_slabs(slabs);
  // Slab by slab, the parts in order.
  auto merge = [&](std::size_t k_begin, std::size_t k_end) {
    for (const ProfileAccumulator& part : parts_) {
      profiles_.add_slabs(part, k_begin, k_end);
      block.add_slabs(part, k_begin, k_end);
    }
  };
  if (team && slabs > 1) {
    const int ranges = static_cast<int>(std::min<std::size_t>(slabs, 2 * static_cast<std::size_t>(team->size())));
    team->run_chunks(ranges, [&](int r) {
      merge(slabs * static_cast<std::size_t>(r) / static_cast<std::size_t>(ranges),
            slabs * static_cast<std::size_t>(r + 1) / static_cast<std::size_t>(ranges));
    });
  } else {
    merge(0, slabs);
  }
  profiles_.end_sample();
  block.end_sample();
}

ChuteObservers::Derived ChuteObservers::derive() const {
  Derived d;
  d.profiles = profiles_.result(config_.angle_deg, t_col_);
  DepthProfiles& prof = d.profiles;
  RheologyResults& rh = d.rheology;
  rh.h = pile_height(prof);
  d.z_lo = config_.bulk_lo * rh.h;
  d.z_hi = config_.bulk_hi * rh.h;
  d.bulk = lifetimes_.combined(d.z_lo, d.z_hi);

  // Per-slab mean lifetimes onto the profile's slabs (same origin and width).
  const auto& slabs = lifetimes_.slabs();
  for (std::size_t k = 0; k < prof.z.size(); ++k) {
    const std::size_t s = k + prof.first_slab;
    if (s >= slabs.size()) break;
    const double n = slabs[s].linear.total();
    prof.tau_c_mean_star[k] = n > 0.0 ? slabs[s].sum_tau_star / n : 0.0;
  }

  rh.fit = fit_rheology(prof.z, prof.vx, prof.sigma_xz, d.z_lo, d.z_hi);
  if (rh.fit.ok) {
    for (std::size_t k = 0; k < prof.z.size(); ++k)
      prof.omega[k] = prof.sigma_xz[k] > 0.0 ? omega_at(rh.fit, prof.sigma_xz[k]) : 0.0;
    const double sigma_mid = sigma_xz_mid(prof, rh.h);
    rh.omega_mid = omega_at(rh.fit, sigma_mid);
    rh.shear_rate_mid = shear_rate_from_stress(rh.fit.kappa, rh.fit.beta, sigma_mid);
    const LifetimeSummary s = LifetimeObserver::summarize(d.bulk, config_.tau_l_threshold);
    rh.gdot_tau_l_mid = rh.shear_rate_mid * s.tau_l_star * t_col_;
  }
  fit_blocks(rh, d.z_lo, d.z_hi);
  return d;
}

std::size_t ChuteObservers::block_of(std::int64_t step) const {
  // Step start_step_ + 1 is the first sampled one.
  const std::int64_t first = stretch_start_ >= 0 ? stretch_start_ : start_step_;
  const std::int64_t k = std::max<std::int64_t>(0, step - first - 1);
  const auto n = static_cast<std::int64_t>(block_profiles_.size());
  return static_cast<std::size_t>(std::min<std::int64_t>(n - 1, k * n / sample_steps_));
}

void ChuteObservers::fit_blocks(RheologyResults& rh, double z_lo, double z_hi) const {
  // The whole sampling's pile height and bulk range, so that the stretches
  // differ only in what was sampled.
  rh.omega_mid_blocks.assign(block_profiles_.size(), std::numeric_limits<double>::quiet_NaN());
  std::vector<double> fitted;
  for (std::size_t b = 0; b < block_profiles_.size(); ++b) {
    if (block_profiles_[b].samples() < 2) continue;
    const DepthProfiles prof = block_profiles_[b].result(config_.angle_deg, t_col_);
    const RheologyFit fit = fit_rheology(prof.z, prof.vx, prof.sigma_xz, z_lo, z_hi);
    if (!fit.ok) continue;
    const double omega = omega_at(fit, sigma_xz_mid(prof, rh.h));
    rh.omega_mid_blocks[b] = omega;
    fitted.push_back(omega);
  }
  rh.omega_mid_block_err = std::numeric_limits<double>::quiet_NaN();
  const auto n = static_cast<double>(fitted.size());
  if (fitted.size() >= 2) {
    double mean = 0.0, var = 0.0;
    for (double o : fitted) mean += o / n;
    for (double o : fitted) var += (o - mean) * (o - mean) / (n - 1.0);
    rh.omega_mid_block_err = std::sqrt(var / n);
  }
}

void ChuteObservers::fill_live(Progress& pr) const {
  if (profiles_.samples() < 2) return;
  const Derived d = derive();
  const LifetimeSummary s = LifetimeObserver::summarize(d.bulk, config_.tau_l_threshold);
  pr.lifetimes = s.count;
  pr.mean_tau_star = s.mean_tau_star;
  pr.tau_l_star = s.tau_l_star;
  pr.h = d.rheology.h;
  const RheologyFit& fit = d.rheology.fit;
  pr.fit_ok = fit.ok;
  if (fit.ok) {
    pr.omega_mid = d.rheology.omega_mid;
    pr.kappa = fit.kappa;
    pr.beta = fit.beta;
    pr.kappa_err = fit.kappa_err;
    pr.beta_err = fit.beta_err;
    pr.omega_mid_block_err =
        std::isfinite(d.rheology.omega_mid_block_err) ? d.rheology.omega_mid_block_err : 0.0;
  }
  pr.log_edges = d.bulk.log.edges();
  pr.log_density = d.bulk.log.density();
}

void ChuteObservers::finish(const Simulation& sim, RunResults& res) const {
  const Derived d = derive();
  res.profiles = d.profiles;
  res.rheology = d.rheology;

  LifetimeObserver open = lifetimes_;
  open.finish(sim.neighbors(), sim.particles(), sim.step_count());
  LifetimeResults& lr = res.contacts;
  lr.linear_edges = d.bulk.linear.edges();
  lr.linear_density = d.bulk.linear.density();
  lr.log_edges = d.bulk.log.edges();
  lr.log_density = d.bulk.log.density();
  lr.bulk = LifetimeObserver::summarize(d.bulk, config_.tau_l_threshold);
  lr.bulk_z_lo = d.z_lo;
  lr.bulk_z_hi = d.z_hi;
  lr.censored = open.censored();
  lr.censored_base = open.censored_base();
  lr.base_count = open.base_count();
  lr.base_mean_tau_star = open.base_count() > 0 ? open.base_sum_tau_star() / static_cast<double>(open.base_count()) : 0.0;
  lr.n_c = n_c_samples_ > 0 ? n_c_sum_ / static_cast<double>(n_c_samples_) : 0.0;
  for (std::size_t k = 0; k < lifetimes_.slabs().size(); ++k) {
    const auto& s = lifetimes_.slabs()[k];
    lr.slab_z.push_back(lifetimes_.slab_centre(k));
    const std::vector<double> lin = s.linear.density();
    lr.slab_linear_density.insert(lr.slab_linear_density.end(), lin.begin(), lin.end());
    const std::vector<double> dens = s.log.density();
    lr.slab_log_density.insert(lr.slab_log_density.end(), dens.begin(), dens.end());
    const double n = s.linear.total();
    lr.slab_count.push_back(n);
    lr.slab_mean_tau_star.push_back(n > 0.0 ? s.sum_tau_star / n : 0.0);
  }
}

}  // namespace chute
