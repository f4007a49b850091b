// An allocation that fails on a thread team's worker (out of memory in the
// middle of a step: a neighbour list row buffer or a block's ended
// contacts growing) fails that step with std::bad_alloc on the calling
// thread, as it would on one thread, instead of ending the process or
// leaving the other threads waiting for the failed one's work. The daemon
// relies on it: it fails such a job with "out of memory" and goes on.
//
// This executable replaces the global operator new so that, while armed,
// every allocation made on a thread other than the test's own fails.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <thread>

#include "core/chute_builder.h"
#include "core/rng.h"
#include "core/simulation.h"

namespace {

std::atomic<bool> g_fail_off_main{false};
const std::thread::id g_main = std::this_thread::get_id();

}  // namespace

void* operator new(std::size_t n) {
  if (g_fail_off_main.load(std::memory_order_relaxed) && std::this_thread::get_id() != g_main)
    throw std::bad_alloc();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace chute {
namespace {

// A chute just built, its lattice of flowing spheres given random
// velocities of up to 20 sqrt(gd): collisions begin and end within the
// first few hundred steps, so the blocks' event buffers and the list's
// rows grow.
struct HotChute {
  ChuteState state;
  ContactParams contact;
  SimulationOptions options;
};

HotChute hot_chute(int threads) {
  ChuteGeometry geo;
  geo.base_length = 16.0;
  geo.base_width = 16.0;
  geo.flowing_particles = 6000;
  HotChute s{build_chute(geo), {}, {}};
  Rng rng(3);
  Particles& p = s.state.particles;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.frozen[i]) p.v[i] = {rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-20, 20)};
  s.contact.gamma_n = ContactParams::gamma_n_for_restitution(s.contact.kn, 0.88);
  s.options.threads = threads;
  s.options.gravity = {0.39, 0.0, -0.92};
  return s;
}

// Runs `attempts` times (until one fails): a simulation on 3 threads built
// and stepped with the workers' allocations failing from `arm_at` on
// (construction, whose first list build runs on the team, or the first
// step). Returns how many attempts failed with bad_alloc; any other
// outcome than success or bad_alloc fails the test, and a hang times out.
int failing_attempts(bool arm_before_construction, int attempts) {
  const HotChute s = hot_chute(3);
  int failed = 0;
  for (int a = 0; a < attempts && failed == 0; ++a) {
    try {
      g_fail_off_main = arm_before_construction;
      Simulation sim(s.state.particles, s.state.box, s.contact, s.options);
      sim.set_record_contact_events(true);  // as the observers do: blocks' event buffers
      g_fail_off_main = true;
      sim.run(300);
    } catch (const std::bad_alloc&) {
      ++failed;
    }
    g_fail_off_main = false;
  }
  return failed;
}

TEST(TeamOutOfMemory, AFailedAllocationOnAWorkerDuringAListBuildThrowsOnTheCaller) {
  EXPECT_GT(failing_attempts(true, 30), 0) << "no worker ever joined a list build: nothing was tested";
}

TEST(TeamOutOfMemory, AFailedAllocationOnAWorkerDuringAStepThrowsOnTheCaller) {
  EXPECT_GT(failing_attempts(false, 30), 0) << "no worker ever allocated in a step: nothing was tested";
}

// After such failures the process is whole: a fresh run on 3 threads gives
// the bits of one on 2 (the pair loop's sums depend on the block count
// only, the same for 2 to 4 threads).
TEST(TeamOutOfMemory, RunsAfterAFailureAreUnharmed) {
  ASSERT_GT(failing_attempts(false, 30), 0);
  const HotChute three = hot_chute(3), two = hot_chute(2);
  Simulation a(three.state.particles, three.state.box, three.contact, three.options);
  Simulation b(two.state.particles, two.state.box, two.contact, two.options);
  a.run(300);
  b.run(300);
  EXPECT_EQ(a.particles().x, b.particles().x);
  EXPECT_EQ(a.particles().omega, b.particles().omega);
}

}  // namespace
}  // namespace chute
