// The one pair loop: walks the half neighbour list, applies the contact law
// to every touching pair, Newton's third law once, and keeps each pair's
// contact history (spring, birth step) current.
#pragma once

#include <cstdint>
#include <vector>

#include "core/box.h"
#include "core/contact_params.h"
#include "core/neighbor_list.h"
#include "core/particles.h"

namespace chute {

// A contact that ended: it touched from birth_step (the first force
// evaluation with overlap) up to but not including death_step.
struct ContactEvent {
  std::int64_t birth_step;
  std::int64_t death_step;
  double birth_z;  // midpoint height at birth, d
  bool with_base;
};

struct PairStats {
  std::int64_t flowing_contacts = 0;  // touching flowing-flowing pairs
  std::int64_t base_contacts = 0;     // touching flowing-base pairs
};

class PairForces {
 public:
  explicit PairForces(const ContactParams& params) : params_(params), kt_(params.kt()) {}

  // Adds contact forces and torques to p.force and p.torque (the caller zeroes
  // them). `step` stamps the birth of new contacts. With threads > 1 each
  // thread takes a fixed block of rows and sums into its own buffer, and the
  // buffers are reduced in thread order: for a given thread count the bits
  // depend on the state only, not on when the list was rebuilt. Without
  // `update_history` the springs are read but not advanced, as when forces
  // are recomputed for an unchanged state (set-up, restart).
  PairStats compute(double dt, std::int64_t step, const Box& box, Particles& p,
                    NeighborList& list, int threads, bool update_history = true);

  const ContactParams& params() const { return params_; }

  // The force on i of every touching pair (i, j), evaluated from the stored
  // springs without advancing them, and r_ij = x_i - x_j (minimum image).
  struct ContactForce {
    std::uint32_t i, j;
    Vec3 r_ij;
    Vec3 force_i;
  };
  void contact_forces(double dt, const Box& box, const Particles& p, const NeighborList& list,
                      std::vector<ContactForce>& out) const;

  // When on, compute() collects the contacts that ended in that call.
  void set_record_events(bool on) { record_events_ = on; }
  const std::vector<ContactEvent>& ended_contacts() const { return events_; }

 private:
  ContactParams params_;
  double kt_;
  bool record_events_ = false;
  std::vector<ContactEvent> events_;
  std::vector<std::vector<ContactEvent>> thread_events_;
  std::vector<std::vector<Vec3>> thread_force_, thread_torque_;
};

}  // namespace chute
