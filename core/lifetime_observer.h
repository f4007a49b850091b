// Contact lifetimes (docs/model.md, "What is measured"): every contact that is
// born and ends inside the sampling window enters P(tau_c*), tau_c* =
// tau_c / t_col, by the depth of its midpoint at birth; contacts still open
// when sampling ends are counted as censored. Flowing-flowing contacts are
// the distribution; contacts with the base are counted separately.
#pragma once

#include <cstdint>
#include <vector>

#include "core/histogram.h"
#include "core/neighbor_list.h"
#include "core/pair_forces.h"
#include "core/particles.h"
#include "core/run_results.h"

namespace chute {

class ThreadTeam;

class LifetimeObserver {
 public:
  // Bins: linear up to linear_max, of linear_width rounded to a whole
  // number of steps (dt / t_col), edges half a step off the lifetimes;
  // logarithmic from 1e-2 to 1e4 at log_bins_per_decade. Slabs of slab_thickness from
  // z_origin upward, as in the depth profiles.
  LifetimeObserver(double t_col, double dt, double slab_thickness, double z_origin = -1.0,
                   double linear_max = 100.0, double linear_width = 0.1,
                   int log_bins_per_decade = 10);

  // Sampling starts at this step: contacts born before it are ignored.
  void start(std::int64_t step) { start_step_ = step; }
  // With a team, its threads take slab ranges, each binning the events of
  // its slabs in the order given: the same sums as on one thread, to the bit.
  void record(const std::vector<ContactEvent>& ended, ThreadTeam* team = nullptr);
  // Counts the contacts still open (born inside the window) as censored;
  // `step` is the current one.
  void finish(const NeighborList& list, const Particles& p, std::int64_t step);

  struct Slab {
    Histogram linear, log;
    double sum_tau_star = 0.0;
    double max_tau_star = 0.0;
  };
  // Sum of the slabs whose centres lie in [z_lo, z_hi].
  Slab combined(double z_lo, double z_hi) const;
  static LifetimeSummary summarize(const Slab& s, double tau_l_threshold);

  const std::vector<Slab>& slabs() const { return slabs_; }
  double slab_centre(std::size_t k) const { return z0_ + (static_cast<double>(k) + 0.5) * dz_; }
  std::int64_t base_count() const { return base_count_; }
  double base_sum_tau_star() const { return base_sum_; }
  std::int64_t censored() const { return censored_; }
  std::int64_t censored_base() const { return censored_base_; }
  double slab_thickness() const { return dz_; }

  // Accumulator state, for checkpoints (slab histograms are rebuilt with
  // this observer's bins and filled from the raw counts).
  struct State {
    std::int64_t start_step = 0, base_count = 0;
    double base_sum = 0.0;
    std::vector<std::vector<double>> linear_raw, log_raw;
    std::vector<double> sum_tau_star, max_tau_star;
  };
  State state() const;
  void restore(const State& s);

 private:
  Slab& slab_at(double z);
  std::size_t slab_index(double z) const;
  // The events of slabs [k_begin, k_end) and, with `base`, those with the base.
  void record_slabs(const std::vector<ContactEvent>& ended, std::size_t k_begin, std::size_t k_end,
                    bool base);
  Slab empty_slab() const;
  Slab blank_;

  double t_col_, dt_, dz_, z0_;
  double linear_max_, linear_width_;
  double linear_lo_ = 0.0;
  int linear_bins_ = 1;
  int log_per_decade_;
  std::int64_t start_step_ = 0;
  std::vector<Slab> slabs_;
  std::int64_t base_count_ = 0, censored_ = 0, censored_base_ = 0;
  double base_sum_ = 0.0;
};

}  // namespace chute
