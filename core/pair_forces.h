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

struct PairStats {
  std::int64_t flowing_contacts = 0;  // touching flowing-flowing pairs
  std::int64_t base_contacts = 0;     // touching flowing-base pairs
};

class PairForces {
 public:
  explicit PairForces(const ContactParams& params) : params_(params), kt_(params.kt()) {}

  // Adds contact forces and torques to p.force and p.torque (the caller zeroes
  // them). `step` stamps the birth of new contacts. With threads > 1 each
  // thread sums into its own buffer and the buffers are reduced in a fixed
  // order, so a given thread count always gives the same bits. Without
  // `update_history` the springs are read but not advanced, as when forces
  // are recomputed for an unchanged state (set-up, restart).
  PairStats compute(double dt, std::int64_t step, const Box& box, Particles& p,
                    NeighborList& list, int threads, bool update_history = true);

  const ContactParams& params() const { return params_; }

 private:
  ContactParams params_;
  double kt_;
  std::vector<std::vector<Vec3>> thread_force_, thread_torque_;
};

}  // namespace chute
