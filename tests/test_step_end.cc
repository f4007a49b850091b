// Steps that end StepEnd::kDriftAhead (the next step's first half kick and
// drift fused into this step's second half kick) against steps that all end
// synchronously: the same arithmetic in another order of passes, so the
// same bits, on one thread and on a team, across list rebuilds and spatial
// sorts. And the mid-step state is not readable.
#include <gtest/gtest.h>

#include <stdexcept>

#include "core/chute_builder.h"
#include "core/simulation.h"
#include "settled_pile.h"

namespace chute {
namespace {

Simulation hot_flow(const ChuteState& pile, int threads) {
  ContactParams c;
  c.gamma_n = ContactParams::gamma_n_for_restitution(c.kn, 0.88);
  c.gamma_t = 10.0;
  SimulationOptions opt;
  opt.threads = threads;
  opt.gravity = chute_gravity(24.0);
  opt.sort_interval = 100;
  return Simulation(testing::hot_packet(pile, 2.0, 7), pile.box, c, opt);
}

class StepEndBits : public ::testing::TestWithParam<int> {};

TEST_P(StepEndBits, DriftingAheadGivesTheSameBitsAsSynchronousSteps) {
  const ChuteState pile = testing::settled_pile(6.0, 6.0, 300);
  Simulation sync = hot_flow(pile, GetParam());
  Simulation ahead = hot_flow(pile, GetParam());
  sync.set_record_contact_events(true);
  ahead.set_record_contact_events(true);
  std::int64_t ended_sync = 0, ended_ahead = 0, compared = 0;
  constexpr int kSteps = 1500;
  for (int k = 1; k <= kSteps; ++k) {
    sync.step(StepEnd::kSynchronous);
    // Synchronous now and then, at irregular steps, as a run's samples are.
    const bool look = k % 37 == 0 || k % 101 == 0 || k == kSteps;
    ahead.step(look ? StepEnd::kSynchronous : StepEnd::kDriftAhead);
    ended_sync += static_cast<std::int64_t>(sync.ended_contacts().size());
    ended_ahead += static_cast<std::int64_t>(ahead.ended_contacts().size());
    ASSERT_EQ(ahead.contacts().flowing_contacts, sync.contacts().flowing_contacts) << "step " << k;
    ASSERT_EQ(ahead.contacts().base_contacts, sync.contacts().base_contacts) << "step " << k;
    if (!look) continue;
    const Particles& a = ahead.particles();
    const Particles& s = sync.particles();
    ASSERT_EQ(a.x, s.x) << "step " << k;
    ASSERT_EQ(a.v, s.v) << "step " << k;
    ASSERT_EQ(a.omega, s.omega) << "step " << k;
    ASSERT_EQ(a.force, s.force) << "step " << k;
    ASSERT_EQ(a.torque, s.torque) << "step " << k;
    ASSERT_EQ(a.id, s.id) << "step " << k;
    ++compared;
  }
  EXPECT_EQ(ended_ahead, ended_sync);
  EXPECT_GT(ended_sync, 1000);
  EXPECT_GT(compared, 50);
  // The fused drift also decides the rebuilds: the same ones, and enough of
  // them (and of the sorts) to mean something.
  EXPECT_EQ(ahead.neighbors().build_count(), sync.neighbors().build_count());
  EXPECT_GE(sync.neighbors().build_count(), 10);
  EXPECT_EQ(ahead.sort_count(), sync.sort_count());
  EXPECT_GE(sync.sort_count(), 10);
}

INSTANTIATE_TEST_SUITE_P(Threads, StepEndBits, ::testing::Values(1, 2));

TEST(StepEnd, TheMidStepStateCannotBeRead) {
  const ChuteState pile = testing::settled_pile(6.0, 6.0, 100);
  Simulation sim = hot_flow(pile, 1);
  sim.step(StepEnd::kDriftAhead);
  EXPECT_TRUE(sim.mid_step());
  EXPECT_THROW(sim.particles(), std::logic_error);
  EXPECT_THROW(sim.mutable_particles(), std::logic_error);
  EXPECT_THROW(sim.kinetic_energy(), std::logic_error);
  EXPECT_THROW(sim.state(), std::logic_error);
  EXPECT_THROW(sim.refresh(), std::logic_error);
  std::vector<PairForces::ContactForce> forces;
  EXPECT_THROW(sim.contact_forces(forces), std::logic_error);
  // What the lifetimes need stays readable.
  EXPECT_EQ(sim.step_count(), 1);
  EXPECT_GE(sim.contacts().flowing_contacts, 0);
  sim.step();
  EXPECT_FALSE(sim.mid_step());
  EXPECT_NO_THROW(sim.state());
  EXPECT_EQ(sim.step_count(), 2);
}

}  // namespace
}  // namespace chute
