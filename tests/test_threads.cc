// The threaded pair loop (per-thread force buffers, reduced in a fixed
// order) against the single-threaded one. Registered with PROCESSORS 2 so
// that ctest does not run it beside another test: two spinning OpenMP
// threads on one free core are slow.
#include <gtest/gtest.h>

#include <algorithm>

#include "core/simulation.h"
#include "core/units.h"
#include "settled_pile.h"

namespace chute {
namespace {

Simulation frictional_packet(const ChuteState& pile, int threads) {
  ContactParams c;
  c.gamma_n = ContactParams::gamma_n_for_restitution(c.kn, 0.88);
  c.gamma_t = 10.0;
  SimulationOptions opt;
  opt.threads = threads;
  return Simulation(testing::hot_packet(pile, 0.5, 11), pile.box, c, opt);
}

TEST(Threads, TwoThreadsGiveTheSameForcesAndConserveMomentum) {
  const ChuteState pile = testing::settled_pile(6.0, 6.0, 250);
  Simulation one = frictional_packet(pile, 1);
  Simulation two = frictional_packet(pile, 2);
  auto momentum = [](const Simulation& s) {
    Vec3 m{};
    for (const Vec3& v : s.particles().v) m += units::kMass * v;
    return m;
  };
  const Vec3 m0 = momentum(two);
  // Same state, same forces up to the order of summation.
  for (int k = 0; k < 20; ++k) {
    one.step();
    two.step();
  }
  double max_rel = 0.0;
  for (std::size_t i = 0; i < one.particles().size(); ++i) {
    const double scale = std::max(1.0, norm(one.particles().force[i]));
    max_rel = std::max(max_rel, norm(one.particles().force[i] - two.particles().force[i]) / scale);
    max_rel = std::max(max_rel, norm(one.particles().torque[i] - two.particles().torque[i]) / scale);
  }
  EXPECT_LT(max_rel, 1e-12);
  EXPECT_EQ(one.contacts().flowing_contacts, two.contacts().flowing_contacts);
  two.run(5'000);
  EXPECT_LT(norm(momentum(two) - m0), 1e-10);
}

}  // namespace
}  // namespace chute
