// A dense pile at rest on a frozen base, for tests that need lasting
// contacts from the first step: the chute builder's lattice dropped under
// vertical gravity and left to come to rest (about 7 tau for ten layers).
#pragma once

#include <cstdint>

#include "core/chute_builder.h"
#include "core/rng.h"
#include "core/simulation.h"

namespace chute::testing {

inline ChuteState settled_pile(double length, double width, std::int64_t flowing,
                               std::uint64_t seed = 7) {
  ChuteGeometry geo;
  geo.base_length = length;
  geo.base_width = width;
  geo.flowing_particles = flowing;
  geo.seed = seed;
  ChuteState s = build_chute(geo);
  ContactParams c;
  c.gamma_n = ContactParams::gamma_n_for_restitution(c.kn, 0.5);
  SimulationOptions opt;
  opt.gravity = {0.0, 0.0, -1.0};
  Simulation sim(std::move(s.particles), s.box, c, opt);
  sim.run(80'000);
  s.particles = sim.particles();
  for (std::size_t i = 0; i < s.particles.size(); ++i) {
    s.particles.v[i] = {};
    s.particles.omega[i] = {};
  }
  return s;
}

// The pile's flowing spheres without the base, with random velocities in
// [-speed, speed]^3: a dense, hot packet.
inline Particles hot_packet(const ChuteState& pile, double speed, std::uint64_t seed) {
  Particles p;
  Rng rng(seed);
  for (std::size_t i = 0; i < pile.particles.size(); ++i) {
    if (pile.particles.frozen[i]) continue;
    p.add(pile.particles.x[i],
          {rng.uniform(-speed, speed), rng.uniform(-speed, speed), rng.uniform(-speed, speed)}, false);
  }
  return p;
}

}  // namespace chute::testing
