// Time integration of a granular system: velocity Verlet for positions and
// angular velocities (as LAMMPS fix nve/sphere), frozen spheres held still,
// a uniform gravity on the flowing ones, contact forces from PairForces over
// a Verlet list that is rebuilt when any sphere has moved half the skin.
// The spheres are reordered by cell from time to time (see
// SimulationOptions::sort_interval; the order of the arrays changes and
// Particles::id follows the spheres), so that spheres close in space are
// close in memory.
#pragma once

#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

#include "core/box.h"
#include "core/contact_params.h"
#include "core/neighbor_list.h"
#include "core/pair_forces.h"
#include "core/particles.h"
#include "core/thread_team.h"

namespace chute {

// Wall time spent in each part of step(), seconds, summed since construction.
// The displacement check is fused with the drift, and the second half kick
// with the end of the force computation; the calling thread's share of
// those loops is counted as integration.
struct StepTimings {
  double integrate = 0.0;  // both half kicks, the drift and the displacement check
  double neighbor = 0.0;   // spatial sorts and list rebuilds
  double pair = 0.0;       // contact forces
};

struct SimulationOptions {
  double dt = 1e-4;    // tau
  double skin = 0.1;   // d
  int threads = 1;
  Vec3 gravity{};      // acceleration, g
  // Spatial sorting of the spheres by cell, which keeps the pair loop's
  // memory accesses local and the threads' force halos small: n > 0 sorts
  // at construction and in every step whose count is a multiple of n (so
  // that a resumed run sorts where the original did); n < 0 never sorts; 0
  // (automatic) sorts every kAutoSortInterval steps when there are at least
  // kAutoSortMinParticles spheres (below that everything fits in the caches
  // and the order is left as given).
  std::int64_t sort_interval = 0;
  static constexpr std::int64_t kAutoSortInterval = 1000;
  static constexpr std::size_t kAutoSortMinParticles = 4096;
  // Rebuild the neighbour list at every step whether needed or not: for
  // tests that check that history survives rebuilds, and for debugging.
  bool rebuild_every_step = false;
};

class Simulation {
 public:
  // Computes the initial forces, so that the first step is a true
  // velocity-Verlet step. Throws std::invalid_argument on a box narrower than
  // twice the neighbour cutoff.
  Simulation(Particles particles, const Box& box, const ContactParams& contact,
             const SimulationOptions& options);

  // The exact state of a simulation between two steps: positions,
  // velocities, spins, the forces and torques already computed for this
  // state (recomputing them would use full-step velocities in the dashpots,
  // where the step used half-step ones), and the open contacts.
  struct State {
    Particles particles;
    std::int64_t step = 0;
    PairStats contacts;
    struct Contact {
      std::uint32_t i, j;  // i < j
      ContactHistory history;
    };
    std::vector<Contact> open_contacts;
  };
  State state() const;
  // Continues from a saved state bit for bit (forces are not recomputed).
  Simulation(State state, const Box& box, const ContactParams& contact,
             const SimulationOptions& options);

  // One velocity-Verlet step: half kick, drift, forces, half kick.
  void step();
  void run(std::int64_t steps) {
    for (std::int64_t s = 0; s < steps; ++s) step();
  }

  const Particles& particles() const { return p_; }
  // Direct access for tests and scenarios; call refresh() after moving
  // spheres so that the list and the forces follow. Forces are then
  // evaluated with the current (full-step) velocities, so refresh() is not a
  // no-op for a damped system: an exact restart must restore forces instead.
  Particles& mutable_particles() { return p_; }
  void refresh();

  const Box& box() const { return box_; }
  const ContactParams& contact() const { return pair_.params(); }
  const SimulationOptions& options() const { return opt_; }
  const NeighborList& neighbors() const { return list_; }
  std::int64_t step_count() const { return step_; }
  double time() const { return static_cast<double>(step_) * opt_.dt; }
  // Touching pairs at the last force evaluation.
  const PairStats& contacts() const { return stats_; }
  void set_threads(int threads) { opt_.threads = threads; }
  std::int64_t sort_count() const { return sorts_; }
  const StepTimings& timings() const { return timings_; }
  // Contacts that ended during the last step, when recording is on.
  void set_record_contact_events(bool on) { pair_.set_record_events(on); }
  const std::vector<ContactEvent>& ended_contacts() const { return pair_.ended_contacts(); }
  // Forces of the touching pairs in the current state (for stress), in
  // list order: collected, or passed one by one to f(const ContactForce&).
  void contact_forces(std::vector<PairForces::ContactForce>& out) const {
    pair_.contact_forces(opt_.dt, box_, p_, list_, out);
  }
  template <class F>
  void for_each_contact_force(F&& f) const {
    pair_.for_each_contact_force(opt_.dt, box_, p_, list_, f);
  }
  // Those of the list's rows [begin, end) (pairs (i, j) with begin <= i < end).
  template <class F>
  void for_each_contact_force(std::size_t begin, std::size_t end, F&& f) const {
    pair_.for_each_contact_force_of_rows(opt_.dt, box_, p_, list_, begin, end, f);
  }
  // The stepping loop's team (null on one thread, or before the first
  // force evaluation), for work between steps such as the observers'.
  // Not while a step runs: the team is not reentrant.
  ThreadTeam* thread_team() const { return team_.get(); }

  // Energies of the flowing spheres (mg d): kinetic (translation+rotation),
  // gravitational potential relative to the origin, and elastic energy
  // stored in the normal and tangential springs of touching pairs.
  double kinetic_energy() const;
  double potential_energy() const;
  double elastic_energy() const;

 private:
  // First half kick, drift, wrap; true when a sphere has moved more than
  // half the skin since the list was built.
  bool kick_drift();
  void compute_forces(bool advance_springs, bool moved_far);
  void sort_spatially();
  // Steps between sorts for this system (0: never).
  std::int64_t sort_every() const;
  ThreadTeam* team();
  void second_kick(std::size_t begin, std::size_t end);

  Particles p_;
  Box box_;
  SimulationOptions opt_;
  PairForces pair_;
  NeighborList list_;
  PairStats stats_;
  StepTimings timings_;
  std::int64_t step_ = 0;
  std::int64_t sorts_ = 0;
  std::unique_ptr<ThreadTeam> team_;
  std::vector<std::uint8_t> far_;  // per drift chunk: a sphere moved more than skin/2
  double kick_seconds_ = 0.0;  // the calling thread's second half kick, this step
  std::thread::id main_thread_;
};

}  // namespace chute
