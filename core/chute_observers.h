// The production observables of a chute run, accumulated online during
// sampling: contact lifetimes (every ended contact, from the pair loop's
// events), depth profiles and stress (sampled at an interval), and from them
// the pile height, the rheology fit and Omega. Cheap enough to stay on in
// every run; the benchmark measures them inside its loop.
#pragma once

#include <cstdint>
#include <vector>

#include "core/lifetime_observer.h"
#include "core/profiles.h"
#include "core/run_config.h"
#include "core/run_results.h"
#include "core/simulation.h"

namespace chute {

class ChuteObservers {
 public:
  ChuteObservers(const RunConfig& config, const Box& box, double t_col, double dt);

  // Sampling begins after the simulation's current step.
  void start(Simulation& sim);
  // Call after every step of the sampling phase. The work runs on the
  // simulation's thread team (or on `team` when given), in parts that do
  // not depend on the thread count: 1, 2 or 3 threads give the same
  // statistics to the bit.
  void after_step(const Simulation& sim) { after_step(sim, sim.thread_team()); }
  void after_step(const Simulation& sim, ThreadTeam* team);

  // Live statistics of what has been sampled so far.
  void fill_live(Progress& progress) const;
  // Final results; counts contacts still open as censored.
  void finish(const Simulation& sim, RunResults& results) const;

  // The stretches start afresh after step `from_step` and span `steps`
  // steps: an extended run's stretches are those of its extension, since
  // the run's first stretches were laid over a shorter sampling.
  void restart_stretches(std::int64_t from_step, std::int64_t steps);

  // Everything accumulated, for checkpoints.
  struct State {
    std::int64_t start_step = 0;
    std::int64_t profile_samples = 0;
    ProfileAccumulator::Sums profile_sums;
    // The same sums per stretch of the sampling (rheology_stretches; empty in
    // checkpoints written before there were any).
    std::vector<std::int64_t> block_samples;
    std::vector<ProfileAccumulator::Sums> block_sums;
    // Where the stretches begin and how many steps they span; -1: at the
    // sampling's start, over the whole sampling (all but extended runs).
    std::int64_t stretch_start = -1, stretch_steps = -1;
    LifetimeObserver::State lifetimes;
    double n_c_sum = 0.0;
    std::int64_t n_c_samples = 0;
  };
  State state() const;
  // Restores a saved state; recording of contact events is switched on.
  void restore(const State& s, Simulation& sim);

 private:
  struct Derived {
    DepthProfiles profiles;
    RheologyResults rheology;
    LifetimeObserver::Slab bulk;
    double z_lo = 0.0, z_hi = 0.0;
  };
  Derived derive() const;
  // The stretch of the sampling that step `step` falls in.
  std::size_t block_of(std::int64_t step) const;
  // Omega(h/2) per stretch and its standard error, into rh.
  void fit_blocks(RheologyResults& rh, double z_lo, double z_hi) const;
  // One profile sample into profiles_ and `block`, in parts (see after_step).
  void sample_profiles(const Simulation& sim, ThreadTeam* team, ProfileAccumulator& block);
  // How many parts a sample of n spheres is cut into: fixed by n alone.
  static int sample_parts(std::size_t n);

  RunConfig config_;
  double t_col_, dt_;
  std::int64_t profile_every_;
  std::int64_t start_step_ = 0;
  ProfileAccumulator profiles_;
  std::int64_t sample_steps_;                   // the stretches' span: the sampling's length
  std::int64_t stretch_start_ = -1;             // -1: start_step_
  std::vector<ProfileAccumulator> block_profiles_;  // per stretch of it
  LifetimeObserver lifetimes_;
  double n_c_sum_ = 0.0;
  std::int64_t n_c_samples_ = 0;
  Box box_;  // for fresh stretches
  std::vector<ProfileAccumulator> parts_;  // a sample's partial sums, reused
};

}  // namespace chute
