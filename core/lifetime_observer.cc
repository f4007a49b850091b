#include "core/lifetime_observer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/thread_team.h"

namespace chute {

LifetimeObserver::LifetimeObserver(double t_col, double dt, double slab_thickness, double z_origin,
                                   double linear_max, double linear_width, int log_bins_per_decade)
    : t_col_(t_col),
      dt_(dt),
      dz_(slab_thickness),
      z0_(z_origin),
      linear_max_(linear_max),
      linear_width_(linear_width),
      log_per_decade_(log_bins_per_decade) {
  // Lifetimes are whole numbers of steps, tau_c* = k q with q = dt / t_col.
  // Bins of a width that is not a multiple of q hold alternately more and
  // fewer of those values, which shows as a comb in P (seen with q = 0.02
  // and width 0.05); so the width is rounded to a multiple of q and the
  // edges sit half a quantum off the values.
  const double q = dt / t_col;
  const double quanta = std::max(1.0, std::round(linear_width / q));
  linear_width_ = quanta * q;
  linear_bins_ = std::max(1, static_cast<int>(std::ceil(linear_max / linear_width_)));
  linear_lo_ = -0.5 * q;
  blank_ = Slab{Histogram::linear(linear_lo_, linear_lo_ + linear_bins_ * linear_width_, linear_bins_),
                Histogram::logarithmic(1e-2, 1e4, log_per_decade_), 0.0, 0.0};
}

// Copies of one blank slab, so that all slabs share their bin edges.
LifetimeObserver::Slab LifetimeObserver::empty_slab() const { return blank_; }

std::size_t LifetimeObserver::slab_index(double z) const {
  return static_cast<std::size_t>(std::max(0.0, std::floor((z - z0_) / dz_)));
}

LifetimeObserver::Slab& LifetimeObserver::slab_at(double z) {
  const std::size_t k = slab_index(z);
  while (slabs_.size() <= k) slabs_.push_back(empty_slab());
  return slabs_[k];
}

void LifetimeObserver::record_slabs(const std::vector<ContactEvent>& ended, std::size_t k_begin,
                                    std::size_t k_end, bool base) {
  for (const ContactEvent& e : ended) {
    if (e.birth_step < start_step_) continue;
    if (e.with_base) {
      if (!base) continue;
      ++base_count_;
      base_sum_ += static_cast<double>(e.death_step - e.birth_step) * dt_ / t_col_;
      continue;
    }
    const std::size_t k = slab_index(e.birth_z);
    if (k < k_begin || k >= k_end) continue;
    const double tau_star = static_cast<double>(e.death_step - e.birth_step) * dt_ / t_col_;
    Slab& s = slabs_[k];
    s.linear.add(tau_star);
    s.log.add(tau_star);
    s.sum_tau_star += tau_star;
    s.max_tau_star = std::max(s.max_tau_star, tau_star);
  }
}

void LifetimeObserver::record(const std::vector<ContactEvent>& ended, ThreadTeam* team) {
  // The slabs first (one pass over the heights), so that the threads only
  // add to slabs of their own.
  std::size_t slabs = 0;
  for (const ContactEvent& e : ended)
    if (!e.with_base && e.birth_step >= start_step_) slabs = std::max(slabs, slab_index(e.birth_z) + 1);
  while (slabs_.size() < slabs) slabs_.push_back(empty_slab());
  // A thread's pass reads every event: worth it only for many of them.
  constexpr std::size_t kMinEventsPerThread = 64;
  const int threads = team ? team->size() : 1;
  if (threads == 1 || ended.size() < kMinEventsPerThread * static_cast<std::size_t>(threads)) {
    record_slabs(ended, 0, slabs_.size(), true);
    return;
  }
  const int parts = std::min(2 * threads, static_cast<int>(std::max<std::size_t>(1, slabs)));
  team->run_chunks(parts, [&](int c) {
    const std::size_t b = slabs * static_cast<std::size_t>(c) / static_cast<std::size_t>(parts);
    const std::size_t e = slabs * static_cast<std::size_t>(c + 1) / static_cast<std::size_t>(parts);
    record_slabs(ended, b, e, c == 0);
  });
}

void LifetimeObserver::finish(const NeighborList& list, const Particles& p, std::int64_t step) {
  for (std::uint32_t i = 0; i < list.rows(); ++i)
    for (std::uint32_t k = list.row_begin(i); k < list.row_end(i); ++k) {
      const ContactHistory& h = list.history(k, step);
      if (h.birth_step < start_step_) continue;  // also skips -1: not touching
      if (p.frozen[i] || p.frozen[list.neighbor(k)]) {
        ++censored_base_;
      } else {
        ++censored_;
      }
    }
}

LifetimeObserver::State LifetimeObserver::state() const {
  State s;
  s.start_step = start_step_;
  s.base_count = base_count_;
  s.base_sum = base_sum_;
  for (const Slab& slab : slabs_) {
    s.linear_raw.push_back(slab.linear.raw());
    s.log_raw.push_back(slab.log.raw());
    s.sum_tau_star.push_back(slab.sum_tau_star);
    s.max_tau_star.push_back(slab.max_tau_star);
  }
  return s;
}

void LifetimeObserver::restore(const State& s) {
  start_step_ = s.start_step;
  base_count_ = s.base_count;
  base_sum_ = s.base_sum;
  slabs_.clear();
  for (std::size_t k = 0; k < s.linear_raw.size(); ++k) {
    Slab slab = empty_slab();
    slab.linear.set_raw(s.linear_raw[k]);
    slab.log.set_raw(s.log_raw[k]);
    slab.sum_tau_star = s.sum_tau_star[k];
    slab.max_tau_star = s.max_tau_star[k];
    slabs_.push_back(std::move(slab));
  }
}

LifetimeObserver::Slab LifetimeObserver::combined(double z_lo, double z_hi) const {
  Slab out = empty_slab();
  for (std::size_t k = 0; k < slabs_.size(); ++k) {
    const double zc = slab_centre(k);
    if (zc < z_lo || zc > z_hi) continue;
    out.linear.merge(slabs_[k].linear);
    out.log.merge(slabs_[k].log);
    out.sum_tau_star += slabs_[k].sum_tau_star;
    out.max_tau_star = std::max(out.max_tau_star, slabs_[k].max_tau_star);
  }
  return out;
}

LifetimeSummary LifetimeObserver::summarize(const Slab& s, double tau_l_threshold) {
  LifetimeSummary out;
  const double n = s.linear.total();
  out.count = static_cast<std::int64_t>(std::llround(n));
  out.mean_tau_star = n > 0.0 ? s.sum_tau_star / n : 0.0;
  out.max_tau_star = s.max_tau_star;
  // Fine linear bins where they reach; past their end the log bins say
  // where the tail drops under the threshold.
  out.tau_l_star = s.linear.overflow() > 0.0 ? std::max(s.linear.last_edge_above(tau_l_threshold),
                                                        s.log.last_edge_above(tau_l_threshold))
                                             : s.linear.last_edge_above(tau_l_threshold);
  return out;
}

}  // namespace chute
