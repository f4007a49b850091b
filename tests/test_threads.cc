// The threaded pair loop (blocks with halo buffers, reduced in a fixed
// order) against the single-threaded one, and the flow they give.
// Registered with PROCESSORS 2 so that ctest does not run it beside
// another test (the team sleeps rather than spins when it has no core, but
// it is still slower).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "core/chute_builder.h"
#include "core/chute_observers.h"
#include "core/lifetime_observer.h"
#include "core/rng.h"
#include "core/simulation.h"
#include "core/thread_team.h"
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

// The settled pile tilted into a dense flow, evolved from the same state
// on 1, 2 and 3 threads (sorted by cell every 500 steps). The runs part
// after a few hundred steps (the order of summation differs and the flow
// is chaotic), but they must be the same flow: time averages of the
// kinetic energy, the downslope velocity and the coordination, and the
// mean lifetime of thousands of contacts, agree within their fluctuations.
// 2 and 3 threads cut the particles into the same 16 blocks, so they agree
// to the bit.
struct FlowStats {
  double ke = 0.0, vx = 0.0, contacts = 0.0, mean_lifetime = 0.0;
  std::int64_t lifetimes = 0;
  Particles end;
};

FlowStats flow(const ChuteState& pile, int threads) {
  ContactParams c;
  c.gamma_n = ContactParams::gamma_n_for_restitution(c.kn, 0.88);
  SimulationOptions opt;
  opt.gravity = chute_gravity(24.0);
  opt.threads = threads;
  opt.sort_interval = 500;
  Simulation sim(pile.particles, pile.box, c, opt);
  sim.run(5'000);
  sim.set_record_contact_events(true);
  FlowStats f;
  constexpr int kSteps = 10'000, kEvery = 10;
  const double n = static_cast<double>(sim.particles().flowing_count());
  double lifetime_sum = 0.0;
  for (int k = 1; k <= kSteps; ++k) {
    sim.step();
    for (const ContactEvent& e : sim.ended_contacts()) {
      if (e.with_base) continue;
      lifetime_sum += static_cast<double>(e.death_step - e.birth_step);
      ++f.lifetimes;
    }
    if (k % kEvery != 0) continue;
    f.ke += sim.kinetic_energy() / n;
    double vx = 0.0;
    for (std::size_t i = 0; i < sim.particles().size(); ++i)
      if (!sim.particles().frozen[i]) vx += sim.particles().v[i].x;
    f.vx += vx / n;
    f.contacts += static_cast<double>(2 * sim.contacts().flowing_contacts + sim.contacts().base_contacts) / n;
  }
  constexpr double kSamples = kSteps / kEvery;
  f.ke /= kSamples;
  f.vx /= kSamples;
  f.contacts /= kSamples;
  f.mean_lifetime = lifetime_sum / static_cast<double>(std::max<std::int64_t>(1, f.lifetimes));
  f.end = sim.particles();
  return f;
}

TEST(Threads, OneAndTwoThreadsGiveTheSameFlowStatistics) {
  const ChuteState pile = testing::settled_pile(6.0, 6.0, 400);
  const FlowStats one = flow(pile, 1), two = flow(pile, 2), three = flow(pile, 3);
  std::printf("1 thread: KE %.4f, vx %.4f, contacts %.4f, lifetime %.2f steps (%lld)\n", one.ke, one.vx,
              one.contacts, one.mean_lifetime, static_cast<long long>(one.lifetimes));
  std::printf("2 threads: KE %.4f, vx %.4f, contacts %.4f, lifetime %.2f steps (%lld)\n", two.ke, two.vx,
              two.contacts, two.mean_lifetime, static_cast<long long>(two.lifetimes));
  ASSERT_GT(one.lifetimes, 5000);
  ASSERT_GT(one.contacts, 2.0);  // dense
  ASSERT_GT(one.vx, 0.1);        // and flowing
  // Seen: 1.5% apart in KE, 1% in vx, 2% in coordination, 3% in the mean
  // lifetime (about 17,000 lifetimes over 1 tau of a 400-sphere flow).
  EXPECT_NEAR(two.ke, one.ke, 0.08 * one.ke);
  EXPECT_NEAR(two.vx, one.vx, 0.08 * one.vx);
  EXPECT_NEAR(two.contacts, one.contacts, 0.08 * one.contacts);
  EXPECT_NEAR(two.mean_lifetime, one.mean_lifetime, 0.08 * one.mean_lifetime);
  // The runs did part: this is a comparison of statistics, not of bits.
  EXPECT_NE(one.end.x, two.end.x);
  EXPECT_EQ(two.end.x, three.end.x);
  EXPECT_EQ(two.end.v, three.end.v);
}

// The observers run on the team in parts fixed by the system alone, and
// merge them in a fixed order: the same state observed on 1, 2 and 3
// threads gives the same sums to the bit. One simulation is stepped and
// three sets of observers, each with its own team, see every step.
void expect_same_sums(const ChuteObservers::State& a, const ChuteObservers::State& b, int threads) {
  SCOPED_TRACE(std::to_string(threads) + " threads against 1");
  EXPECT_EQ(a.profile_samples, b.profile_samples);
  EXPECT_EQ(a.profile_sums.volume, b.profile_sums.volume);
  EXPECT_EQ(a.profile_sums.count, b.profile_sums.count);
  EXPECT_EQ(a.profile_sums.contacts, b.profile_sums.contacts);
  EXPECT_EQ(a.profile_sums.v, b.profile_sums.v);
  EXPECT_EQ(a.profile_sums.vv, b.profile_sums.vv);
  EXPECT_EQ(a.profile_sums.virial, b.profile_sums.virial);
  ASSERT_EQ(a.block_sums.size(), b.block_sums.size());
  for (std::size_t k = 0; k < a.block_sums.size(); ++k) {
    EXPECT_EQ(a.block_sums[k].virial, b.block_sums[k].virial);
    EXPECT_EQ(a.block_sums[k].volume, b.block_sums[k].volume);
  }
  EXPECT_EQ(a.lifetimes.linear_raw, b.lifetimes.linear_raw);
  EXPECT_EQ(a.lifetimes.log_raw, b.lifetimes.log_raw);
  EXPECT_EQ(a.lifetimes.sum_tau_star, b.lifetimes.sum_tau_star);
  EXPECT_EQ(a.lifetimes.base_count, b.lifetimes.base_count);
  EXPECT_EQ(a.lifetimes.base_sum, b.lifetimes.base_sum);
  EXPECT_EQ(a.n_c_sum, b.n_c_sum);
}

TEST(Threads, ObserversGiveTheSameSumsOnOneTwoAndThreeThreads) {
  RunConfig cfg;
  cfg.geometry.base_length = 10.0;
  cfg.geometry.base_width = 10.0;
  cfg.geometry.flowing_particles = 3000;  // several of the observers' parts
  cfg.contact.gamma_n = ContactParams::gamma_n_for_restitution(cfg.contact.kn, 0.88);
  const double dt = cfg.effective_dt();
  cfg.profile_interval = 10 * dt;
  ChuteState s = build_chute(cfg.geometry);
  // Stirred, so that the lattice's spheres collide from the start.
  Rng rng(3);
  for (std::size_t i = 0; i < s.particles.size(); ++i)
    if (!s.particles.frozen[i]) s.particles.v[i] = {rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)};
  SimulationOptions opt;
  opt.dt = dt;
  opt.gravity = chute_gravity(24.0);
  Simulation sim(std::move(s.particles), s.box, cfg.contact, opt);
  sim.run(1'000);
  const double t_col = cfg.contact.collision_time();
  ChuteObservers one(cfg, s.box, t_col, dt), two(cfg, s.box, t_col, dt), three(cfg, s.box, t_col, dt);
  ThreadTeam team2(2), team3(3);
  one.start(sim);
  two.start(sim);
  three.start(sim);
  for (int k = 0; k < 400; ++k) {
    sim.step();
    one.after_step(sim, nullptr);
    two.after_step(sim, &team2);
    three.after_step(sim, &team3);
  }
  const ChuteObservers::State a = one.state();
  ASSERT_GT(a.profile_samples, 30);
  ASSERT_GT(sim.contacts().flowing_contacts, 50);  // contacts in the stress
  double counted = 0.0;
  for (const auto& raw : a.lifetimes.linear_raw)
    for (double c : raw) counted += c;
  ASSERT_GT(counted, 100.0);  // and lifetimes
  expect_same_sums(a, two.state(), 2);
  expect_same_sums(a, three.state(), 3);
}

// Many events at once (a large system's step), which the team bins by
// slab ranges: the same bins and sums as one thread's, to the bit.
TEST(Threads, LifetimesBinnedOnThreadsEqualOneThreads) {
  constexpr double kTcol = 0.005, kDt = 1e-4;
  LifetimeObserver one(kTcol, kDt, 1.0), two(kTcol, kDt, 1.0), three(kTcol, kDt, 1.0);
  for (LifetimeObserver* o : {&one, &two, &three}) o->start(100);
  ThreadTeam team2(2), team3(3);
  Rng rng(5);
  for (int call = 0; call < 20; ++call) {
    std::vector<ContactEvent> ended;
    for (int e = 0; e < 2000; ++e) {
      const auto birth = static_cast<std::int64_t>(rng.uniform(0.0, 5000.0));
      const auto life = static_cast<std::int64_t>(1.0 + rng.uniform(0.0, 1.0) * rng.uniform(0.0, 3000.0));
      ended.push_back({birth, birth + life, rng.uniform(-2.0, 60.0), rng.uniform(0.0, 1.0) < 0.1});
    }
    one.record(ended, nullptr);
    two.record(ended, &team2);
    three.record(ended, &team3);
  }
  const LifetimeObserver::State a = one.state();
  ASSERT_GT(a.base_count, 1000);
  ASSERT_GT(a.linear_raw.size(), 50u);
  for (const LifetimeObserver* o : {&two, &three}) {
    const LifetimeObserver::State b = o->state();
    EXPECT_EQ(a.linear_raw, b.linear_raw);
    EXPECT_EQ(a.log_raw, b.log_raw);
    EXPECT_EQ(a.sum_tau_star, b.sum_tau_star);
    EXPECT_EQ(a.max_tau_star, b.max_tau_star);
    EXPECT_EQ(a.base_count, b.base_count);
    EXPECT_EQ(a.base_sum, b.base_sum);
  }
}

}  // namespace
}  // namespace chute
