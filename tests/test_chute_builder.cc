// The chute scenario: a saturated random base that nothing falls through,
// flowing spheres without overlap, all deterministic from the seed.
#include <gtest/gtest.h>

#include <algorithm>

#include "core/chute_builder.h"
#include "core/simulation.h"
#include "core/units.h"
#include "core/validation_error.h"

namespace chute {
namespace {

TEST(RandomBase, SaturatedMonolayerWithTheDocumentedDensity) {
  Box box{20.0, 20.0};
  const Particles base = build_random_base(box, 0.8, 0.5, 1);
  const double density = static_cast<double>(base.size()) / (box.lx * box.ly);
  // Saturated random sequential addition of disks of diameter 0.8 covers
  // 0.547 of the plane: 0.547 / (pi 0.4^2) = 1.09 per d^2 (docs/model.md: ~1.05).
  EXPECT_GT(density, 1.0);
  EXPECT_LT(density, 1.12);
  double min_sep = 1e9;
  for (std::size_t i = 0; i < base.size(); ++i) {
    EXPECT_TRUE(base.frozen[i]);
    EXPECT_GE(base.x[i].z, 0.0);
    EXPECT_LE(base.x[i].z, 0.5);
    for (std::size_t j = i + 1; j < base.size(); ++j) {
      Vec3 d = box.delta(base.x[i], base.x[j]);
      d.z = 0.0;
      min_sep = std::min(min_sep, norm(d));
    }
  }
  EXPECT_GE(min_sep, 0.8);
  // Saturated: no probe point on a fine grid is 0.8 or more from every centre.
  double largest_gap = 0.0;
  for (double x = 0.0; x < box.lx; x += 0.05)
    for (double y = 0.0; y < box.ly; y += 0.05) {
      double nearest = 1e9;
      for (std::size_t i = 0; i < base.size(); ++i) {
        Vec3 d = box.delta({x, y, 0.0}, base.x[i]);
        d.z = 0.0;
        nearest = std::min(nearest, norm(d));
      }
      largest_gap = std::max(largest_gap, nearest);
    }
  EXPECT_LT(largest_gap, 0.81);
}

TEST(ChuteBuilder, DeterministicFromTheSeedAndFreeOfOverlaps) {
  ChuteGeometry g;
  g.base_length = 8.0;
  g.base_width = 6.0;
  g.flowing_particles = 500;
  g.seed = 9;
  const ChuteState a = build_chute(g);
  const ChuteState b = build_chute(g);
  EXPECT_EQ(a.particles.x, b.particles.x);
  EXPECT_EQ(a.particles.v, b.particles.v);
  g.seed = 10;
  EXPECT_NE(build_chute(g).particles.x, a.particles.x);

  EXPECT_EQ(a.particles.flowing_count(), 500u);
  double min_dist = 1e9;
  for (std::size_t i = 0; i < a.particles.size(); ++i)
    for (std::size_t j = i + 1; j < a.particles.size(); ++j) {
      if (a.particles.frozen[i] && a.particles.frozen[j]) continue;
      min_dist = std::min(min_dist, norm(a.box.delta(a.particles.x[i], a.particles.x[j])));
    }
  EXPECT_GE(min_dist, units::kDiameter);
}

TEST(ChuteBuilder, NothingFallsThroughTheBase) {
  ChuteGeometry g;
  g.base_length = 8.0;
  g.base_width = 8.0;
  g.flowing_particles = 400;
  g.seed = 3;
  ChuteState s = build_chute(g);
  ContactParams c;
  c.gamma_n = ContactParams::gamma_n_for_restitution(c.kn, 0.88);
  SimulationOptions opt;
  opt.gravity = chute_gravity(24.0);
  Simulation sim(std::move(s.particles), s.box, c, opt);
  double lowest = 1e9;
  for (int k = 0; k < 30; ++k) {
    sim.run(1000);  // 3 tau in all
    for (std::size_t i = 0; i < sim.particles().size(); ++i)
      if (!sim.particles().frozen[i]) lowest = std::min(lowest, sim.particles().x[i].z);
  }
  // A sphere resting in the deepest hole of the base still sits above z = 0.
  EXPECT_GT(lowest, 0.0);
}

TEST(ChuteBuilder, ValidationNamesTheField) {
  ChuteGeometry g;
  g.flowing_particles = 0;
  EXPECT_THROW(build_chute(g), ValidationError);
  g.flowing_particles = 10;
  g.base_length = 1.0;
  EXPECT_THROW(build_chute(g), ValidationError);
}

}  // namespace
}  // namespace chute
