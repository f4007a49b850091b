// The integrator against exact results: free fall under tilted gravity,
// energy conservation of an elastic frictionless packet (and its first-order
// convergence in dt), and momentum conservation without external forces.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/chute_builder.h"
#include "core/rng.h"
#include "core/simulation.h"
#include "core/units.h"
#include "settled_pile.h"

namespace chute {
namespace {

TEST(FreeFall, TiltedChuteWithoutContactsIsExactToRounding) {
  const Vec3 g = chute_gravity(23.0);
  const Vec3 x0{3.0, 4.0, 50.0}, v0{0.3, -0.2, 0.5};
  const Vec3 w0{1.0, -2.0, 3.0};
  Particles p;
  p.add(x0, v0, false);
  p.omega[0] = w0;
  Box box{20.0, 20.0};
  SimulationOptions opt;
  opt.dt = 1e-4;
  opt.gravity = g;
  ContactParams c;
  c.gamma_n = 50.0;
  Simulation sim(std::move(p), box, c, opt);
  const int steps = 40'000;  // 4 tau: the sphere crosses the periodic x boundary
  sim.run(steps);
  const double t = sim.time();
  const Vec3 exact = x0 + t * v0 + (0.5 * t * t) * g;
  const Vec3 err = sim.box().delta(sim.particles().x[0], exact);
  // Rounding only: 8e4 half kicks and 4e4 drifts, each off by at most one
  // unit in the last place of |v| ~ 4 or |x| ~ 50 (2.2e-16 relative).
  const double eps = 2.2e-16;
  EXPECT_LT(norm(sim.box().delta(sim.particles().x[0], exact)), 4e4 * 50.0 * eps);
  EXPECT_LT(norm(sim.particles().v[0] - (v0 + t * g)), 8e4 * 4.0 * eps);
  (void)err;
  EXPECT_EQ(sim.particles().omega[0], w0);
}

// A dense, hot, elastic and frictionless packet: the settled pile without
// its base or gravity, stirred with velocities of order 0.5 sqrt(gd). All
// forces are conservative, so kinetic + elastic energy is constant; the
// packet spreads upward slowly and stays dense for the whole run.
struct EnergyRun {
  double max_rel_drift;
  double collisions;  // contact-steps / steps per collision
};

EnergyRun energy_drift(const Particles& start, ContactModel model, double dt_factor,
                       std::int64_t steps) {
  ContactParams c;
  c.model = model;
  c.kn = 2e5;
  c.gamma_n = 0.0;
  c.mu = 0.0;
  SimulationOptions opt;
  opt.dt = c.default_dt() * dt_factor;
  Simulation sim(start, Box{6.0, 6.0}, c, opt);
  auto energy = [&] { return sim.kinetic_energy() + sim.elastic_energy(); };
  const double e0 = energy();
  EnergyRun out{0.0, 0.0};
  double contact_steps = 0.0;
  for (std::int64_t k = 1; k <= steps; ++k) {
    sim.step();
    contact_steps += static_cast<double>(sim.contacts().flowing_contacts);
    if (k % 100 == 0) out.max_rel_drift = std::max(out.max_rel_drift, std::abs(energy() - e0) / e0);
  }
  out.collisions = contact_steps * opt.dt / c.collision_time();
  return out;
}

TEST(Energy, ElasticFrictionlessPacketConservesEnergy) {
  const Particles start = testing::hot_packet(testing::settled_pile(6.0, 6.0, 250), 0.5, 3);
  for (ContactModel model : {ContactModel::kHooke, ContactModel::kHertz}) {
    const char* law = model == ContactModel::kHooke ? "Hooke" : "Hertz";
    const EnergyRun coarse = energy_drift(start, model, 1.0, 100'000);
    const EnergyRun fine = energy_drift(start, model, 0.5, 200'000);
    std::printf("%s: energy drift over 1e5 default steps: %.3e; over the same time at dt/2: %.3e "
                "(%.0f collisions)\n",
                law, coarse.max_rel_drift, fine.max_rel_drift, coarse.collisions);
    EXPECT_GT(coarse.collisions, 2500.0) << law;  // ten per sphere at least
    EXPECT_LT(coarse.max_rel_drift, 0.01) << law;
    EXPECT_LT(fine.max_rel_drift, coarse.max_rel_drift) << law;
  }
}

TEST(Momentum, ConservedToRoundingWithoutGravityAndBase) {
  // A dense, frictional, dissipative packet with internal forces only (two
  // threads: test_threads.cc).
  const ChuteState pile = testing::settled_pile(6.0, 6.0, 250);
  for (int threads : {1}) {
    Particles p = testing::hot_packet(pile, 0.5, 11);
    ContactParams c;
    c.gamma_n = ContactParams::gamma_n_for_restitution(c.kn, 0.88);
    c.gamma_t = 10.0;
    SimulationOptions opt;
    opt.threads = threads;
    Simulation sim(std::move(p), pile.box, c, opt);
    auto momentum = [&] {
      Vec3 m{};
      for (const Vec3& v : sim.particles().v) m += units::kMass * v;
      return m;
    };
    const Vec3 m0 = momentum();
    std::int64_t contact_steps = 0;
    for (int k = 0; k < 10'000; ++k) {
      sim.step();
      contact_steps += sim.contacts().flowing_contacts;
    }
    // About 50 steps per collision: at least four collisions per sphere.
    EXPECT_GT(contact_steps / 50, 1000) << "threads " << threads;
    // 300 spheres of momentum ~1 over 1e4 steps: rounding is ~1e-12.
    EXPECT_LT(norm(momentum() - m0), 1e-10) << "threads " << threads;
  }
}

}  // namespace
}  // namespace chute
