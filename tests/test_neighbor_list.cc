// The Verlet list against a brute-force search, and contact history that
// survives rebuilds.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <utility>
#include <vector>

#include "core/chute_builder.h"
#include "core/neighbor_list.h"
#include "core/rng.h"
#include "core/simulation.h"
#include "core/units.h"
#include "settled_pile.h"

namespace chute {
namespace {

using PairSet = std::set<std::pair<std::uint32_t, std::uint32_t>>;

PairSet brute_force(const Particles& p, const Box& box, double cutoff) {
  PairSet out;
  for (std::uint32_t i = 0; i < p.size(); ++i)
    for (std::uint32_t j = i + 1; j < p.size(); ++j) {
      if (p.frozen[i] && p.frozen[j]) continue;
      if (norm(box.delta(p.x[i], p.x[j])) < cutoff) out.insert({i, j});
    }
  return out;
}

PairSet listed(const NeighborList& list) {
  PairSet out;
  for (std::uint32_t i = 0; i < list.rows(); ++i)
    for (std::uint32_t k = list.row_begin(i); k < list.row_end(i); ++k) out.insert({i, list.neighbor(k)});
  return out;
}

Particles random_particles(Rng& rng, const Box& box, int n, double height) {
  Particles p;
  for (int i = 0; i < n; ++i)
    p.add({rng.uniform(0, box.lx), rng.uniform(0, box.ly), rng.uniform(0, height)}, {},
          rng.uniform() < 0.2);
  return p;
}

TEST(NeighborList, EqualsBruteForceOnRandomPeriodicConfigurations) {
  Rng rng(42);
  // Boxes from barely over two cutoffs (cells wrap onto each other) upward.
  for (const Box box : {Box{2.3, 2.5}, Box{3.3, 3.3}, Box{7.0, 5.0}, Box{12.0, 12.0}}) {
    for (int trial = 0; trial < 3; ++trial) {
      Particles p = random_particles(rng, box, 400, 8.0);
      NeighborList list(0.1);
      list.build(p, box);
      EXPECT_EQ(listed(list), brute_force(p, box, list.cutoff())) << box.lx << " x " << box.ly;

      // Small moves: no rebuild needed, and every contact is still listed.
      for (std::size_t i = 0; i < p.size(); ++i)
        if (!p.frozen[i]) p.x[i] += Vec3{rng.uniform(-0.028, 0.028), rng.uniform(-0.028, 0.028), rng.uniform(-0.028, 0.028)};
      EXPECT_FALSE(list.needs_rebuild(p, box));
      const PairSet all = listed(list);
      for (const auto& pr : brute_force(p, box, units::kDiameter)) EXPECT_TRUE(all.count(pr));

      // A larger move of one sphere asks for a rebuild, after which the list
      // is exact again (positions wrapped back into the box first).
      std::size_t mover = 0;
      while (p.frozen[mover]) ++mover;
      p.x[mover] += Vec3{0.2, 0.0, 0.0};
      EXPECT_TRUE(list.needs_rebuild(p, box));
      for (auto& x : p.x) x = box.wrap(x);
      list.build(p, box);
      EXPECT_EQ(listed(list), brute_force(p, box, list.cutoff()));
    }
  }
}

TEST(NeighborList, ASphereFarAboveThePileIsStillFound) {
  Box box{6.0, 6.0};
  Rng rng(5);
  Particles p = random_particles(rng, box, 200, 4.0);
  p.add({1.0, 1.0, 1e6}, {}, false);
  p.add({1.0, 1.5, 1e6 + 0.3}, {}, false);
  NeighborList list(0.1);
  list.build(p, box);
  EXPECT_EQ(listed(list), brute_force(p, box, list.cutoff()));
}

// A flowing chute run twice: once with the list rebuilt only when needed,
// once rebuilt at every step. Sliding contacts cross many rebuilds in the
// first; their springs must carry over so that both give the same forces.
TEST(NeighborList, ContactHistorySurvivesRebuilds) {
  // From rest, so that contacts last from the start; tilted, so they slide.
  const ChuteState s = testing::settled_pile(5.0, 5.0, 150);
  ContactParams c;
  c.gamma_n = ContactParams::gamma_n_for_restitution(c.kn, 0.88);
  SimulationOptions opt;
  opt.gravity = chute_gravity(25.0);
  Simulation lazy(s.particles, s.box, c, opt);
  opt.rebuild_every_step = true;
  Simulation eager(s.particles, s.box, c, opt);
  // The flow is chaotic, so any difference would grow; the lists differ only
  // in which non-touching pairs they hold, and those contribute nothing.
  constexpr int kSteps = 20'000;  // 2 tau
  std::vector<int> lazy_rebuilds;  // steps at which the lazy list was rebuilt
  for (int k = 0; k < kSteps; ++k) {
    const std::int64_t builds = lazy.neighbors().build_count();
    lazy.step();
    eager.step();
    if (lazy.neighbors().build_count() != builds) lazy_rebuilds.push_back(k + 1);
  }
  EXPECT_GT(lazy_rebuilds.size(), 5u);
  EXPECT_LT(lazy.neighbors().build_count(), kSteps / 10);
  EXPECT_GT(eager.neighbors().build_count(), kSteps);
  // Contacts alive now that were born before at least two lazy rebuilds,
  // with a stretched spring (they slide or roll).
  ASSERT_GE(lazy_rebuilds.size(), 2u);
  const int second_last = lazy_rebuilds[lazy_rebuilds.size() - 2];
  std::int64_t carried = 0;
  const NeighborList& nl = lazy.neighbors();
  for (std::uint32_t i = 0; i < nl.rows(); ++i)
    for (std::uint32_t k = nl.row_begin(i); k < nl.row_end(i); ++k)
      if (nl.history(k, lazy.step_count()).birth_step >= 0 && nl.history(k, lazy.step_count()).birth_step < second_last &&
          norm2(nl.history(k, lazy.step_count()).spring) > 0)
        ++carried;
  EXPECT_GT(carried, 10);

  const Particles& a = lazy.particles();
  const Particles& b = eager.particles();
  double max_rel = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double scale = std::max(1.0, norm(a.force[i]));
    max_rel = std::max(max_rel, norm(a.force[i] - b.force[i]) / scale);
    max_rel = std::max(max_rel, norm(a.torque[i] - b.torque[i]) / scale);
  }
  EXPECT_LT(max_rel, 1e-12);
  EXPECT_EQ(a.x, b.x);
}

// A birth is kept as its step's low 32 bits (ContactBirth): made whole
// again from a later step, across the wrap of the low bits and far beyond
// 2^32 steps, and the midpoint height in single precision.
TEST(NeighborList, BirthStepsAreWholeAgainFromALaterStep) {
  const std::int64_t wrap = std::int64_t{1} << 32;
  for (const std::int64_t birth : {std::int64_t{0}, std::int64_t{77}, wrap - 3, wrap, 5 * wrap + 12345}) {
    const ContactBirth b(birth, 37.3);
    for (const std::int64_t later : {std::int64_t{0}, std::int64_t{1}, std::int64_t{10}, wrap / 2, wrap - 1})
      EXPECT_EQ(b.step(birth + later), birth) << birth << " + " << later;
    EXPECT_EQ(b.z, static_cast<float>(37.3));
  }
}

// A sphere moved far by hand between builds: its contacts are no longer
// listed and go, every other contact keeps its history in its new place
// (the rebuild drops the gone ones before it spreads the rest out).
TEST(NeighborList, ContactsOfASphereMovedAwayGoTheOthersStay) {
  constexpr std::int64_t kNow = 5000;
  Rng rng(9);
  const Box box{8.0, 8.0};
  Particles p = random_particles(rng, box, 600, 6.0);
  NeighborList list(0.1);
  list.build(p, box);
  // Every listed pair gets a history that names it.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
  for (std::uint32_t i = 0; i < list.rows(); ++i)
    for (std::uint32_t k = list.row_begin(i); k < list.row_end(i); ++k) {
      const std::uint32_t j = list.neighbor(k);
      ASSERT_TRUE(list.set_history(i, j, {{1.0 * i, 1.0 * j, 0.5}, 1000 + i, 0.25 * j}));
      pairs.push_back({i, j});
    }
  ASSERT_GT(pairs.size(), 300u);
  // Move a sphere with partners early in the list far up, out of reach.
  const std::uint32_t moved = pairs[pairs.size() / 10].first;
  p.x[moved].z += 50.0;
  list.invalidate();
  list.build(p, box);
  std::size_t kept = 0;
  for (const auto& [i, j] : pairs) {
    bool found = false;
    for (std::uint32_t k = list.row_begin(i); k < list.row_end(i); ++k) {
      if (list.neighbor(k) != j) continue;
      found = true;
      const ContactHistory h = list.history(k, kNow);
      EXPECT_EQ(h.birth_step, 1000 + i);
      EXPECT_EQ(h.birth_z, 0.25 * j);
      EXPECT_EQ(h.spring.x, 1.0 * i);
      EXPECT_EQ(h.spring.y, 1.0 * j);
      EXPECT_TRUE(list.open(k));
    }
    if (i == moved || j == moved) {
      EXPECT_FALSE(found) << i << "-" << j;
    } else {
      EXPECT_TRUE(found) << i << "-" << j;
      kept += found;
    }
  }
  EXPECT_GT(kept, 300u);
  // The pairs new to the list (the moved sphere's only, here) carry nothing.
  for (std::uint32_t i = 0; i < list.rows(); ++i)
    for (std::uint32_t k = list.row_begin(i); k < list.row_end(i); ++k)
      if (i == moved || list.neighbor(k) == moved) {
        EXPECT_FALSE(list.open(k));
        EXPECT_EQ(list.history(k, kNow).birth_step, -1);
      }
}

// The same with the spheres sorted by cell every 97 steps (both runs sort
// at the same steps; the lazy list is rebuilt at each sort), on one and two
// threads: the contact histories follow the reordering.
class HistoryAcrossSorts : public ::testing::TestWithParam<int> {};

TEST_P(HistoryAcrossSorts, LazyAndEagerRebuildsGiveTheSameBits) {
  const ChuteState s = testing::settled_pile(5.0, 5.0, 150);
  ContactParams c;
  c.gamma_n = ContactParams::gamma_n_for_restitution(c.kn, 0.88);
  SimulationOptions opt;
  opt.gravity = chute_gravity(25.0);
  opt.threads = GetParam();
  opt.sort_interval = 97;
  Simulation lazy(s.particles, s.box, c, opt);
  opt.rebuild_every_step = true;
  Simulation eager(s.particles, s.box, c, opt);
  constexpr int kSteps = 10'000;
  lazy.run(kSteps);
  eager.run(kSteps);
  EXPECT_EQ(lazy.sort_count(), 1 + kSteps / 97);
  EXPECT_LT(lazy.neighbors().build_count(), kSteps / 5);
  const Particles& a = lazy.particles();
  const Particles& b = eager.particles();
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.v, b.v);
  EXPECT_EQ(a.omega, b.omega);
  EXPECT_EQ(a.force, b.force);
  // The order did change, and no sphere was lost or duplicated.
  EXPECT_NE(a.id, s.particles.id);
  std::vector<std::int64_t> ids = a.id;
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, s.particles.id);
}

INSTANTIATE_TEST_SUITE_P(Threads, HistoryAcrossSorts, ::testing::Values(1, 2));

// Sorting reorders the spheres and nothing else: each sphere keeps its
// position, velocity, spin and open contacts, and feels the same forces.
TEST(NeighborList, SortingMovesSpheresNotTheirState) {
  const ChuteState s = testing::settled_pile(5.0, 5.0, 150);
  ContactParams c;
  c.gamma_n = 50.0;
  SimulationOptions opt;
  opt.gravity = chute_gravity(25.0);
  opt.sort_interval = -1;
  Simulation plain(s.particles, s.box, c, opt);
  plain.run(200);
  opt.sort_interval = 1;
  Simulation sorted(plain.state(), s.box, c, opt);
  plain.step();
  sorted.step();  // sorts, then computes the forces
  ASSERT_EQ(sorted.sort_count(), 1);
  const Particles& a = plain.particles();
  const Particles& b = sorted.particles();
  ASSERT_NE(a.id, b.id);
  std::vector<std::size_t> where(a.size());
  for (std::size_t k = 0; k < b.size(); ++k) where[static_cast<std::size_t>(b.id[k])] = k;
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::size_t k = where[static_cast<std::size_t>(a.id[i])];
    EXPECT_EQ(a.x[i], b.x[k]);
    EXPECT_EQ(a.frozen[i], b.frozen[k]);
    const double scale = std::max(1.0, norm(a.force[i]));
    worst = std::max(worst, norm(a.force[i] - b.force[k]) / scale);
    worst = std::max(worst, norm(a.torque[i] - b.torque[k]) / scale);
  }
  // Only the order of summation differs.
  EXPECT_LT(worst, 1e-12);
  EXPECT_EQ(plain.contacts().flowing_contacts, sorted.contacts().flowing_contacts);
  EXPECT_EQ(plain.contacts().base_contacts, sorted.contacts().base_contacts);
  EXPECT_EQ(plain.state().open_contacts.size(), sorted.state().open_contacts.size());
}

// A run stopped between two sorts and resumed from its state continues bit
// for bit: sorts happen at step counts, and the state holds the order.
class ResumeAcrossSorts : public ::testing::TestWithParam<int> {};

TEST_P(ResumeAcrossSorts, IsBitIdentical) {
  const ChuteState s = testing::settled_pile(5.0, 5.0, 150);
  ContactParams c;
  c.gamma_n = ContactParams::gamma_n_for_restitution(c.kn, 0.88);
  SimulationOptions opt;
  opt.gravity = chute_gravity(25.0);
  opt.threads = GetParam();
  opt.sort_interval = 50;
  Simulation whole(s.particles, s.box, c, opt);
  whole.run(400);
  Simulation first(s.particles, s.box, c, opt);
  first.run(173);
  Simulation resumed(first.state(), s.box, c, opt);
  resumed.run(400 - 173);
  const Particles& a = whole.particles();
  const Particles& b = resumed.particles();
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.v, b.v);
  EXPECT_EQ(a.omega, b.omega);
  EXPECT_EQ(a.force, b.force);
  EXPECT_EQ(a.torque, b.torque);
}

INSTANTIATE_TEST_SUITE_P(Threads, ResumeAcrossSorts, ::testing::Values(1, 2));

}  // namespace
}  // namespace chute
