// The one pair loop: walks the half neighbour list, applies the contact law
// to every touching pair, Newton's third law once, and keeps each pair's
// contact history (spring, birth step) current.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/box.h"
#include "core/contact_law.h"
#include "core/contact_params.h"
#include "core/neighbor_list.h"
#include "core/particles.h"
#include "core/thread_team.h"
#include "core/units.h"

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

  // Sets p.force to `weight` on flowing spheres and zero on frozen ones,
  // p.torque to zero, and adds the contact forces and torques. `step`
  // stamps the birth of new contacts. Without `update_history` the springs
  // are read but not advanced, as when forces are recomputed for an
  // unchanged state (set-up, restart).
  //
  // With a team, the particles are cut into B = blocks(threads, n) equal
  // blocks. Each thread starts with a run of consecutive blocks that took
  // about a thread's share of the time at the last steps, and takes
  // others' once its own are done (WorkQueue), so that a dense block and a
  // dilute one, or a thread slowed by other work, balance out. A block's
  // rows write the forces of its own particles directly and those of later
  // particles into the block's small halo buffer (particles sorted by cell
  // keep it a few layers of cells long); once the rows of every block
  // that reaches into a block are done (its own and the earlier ones whose
  // halos overlap it: no barrier, so a thread that runs out of rows goes
  // on with the blocks that are ready), the block adds the earlier blocks'
  // halos to its particles in block order.
  // Every particle's force is thus summed in an order fixed by B and the
  // touching pairs alone: the bits depend on the state and on B only, not
  // on when the list was rebuilt nor on which thread took which block (so
  // 2, 3 and 4 threads agree to the bit; one thread sums without blocks).
  // `after_block(ctx, begin, end)`, when given, is called once the forces
  // of particles [begin, end) are final (the integrator's second half kick).
  using BlockFn = void (*)(void* ctx, std::size_t begin, std::size_t end);
  static int blocks(int threads, std::size_t particles);

  PairStats compute(double dt, std::int64_t step, const Box& box, Particles& p,
                    NeighborList& list, ThreadTeam* team, const Vec3& weight,
                    bool update_history = true, BlockFn after_block = nullptr,
                    void* ctx = nullptr);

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
  template <class F>
  void for_each_contact_force(double dt, const Box& box, const Particles& p,
                              const NeighborList& list, F&& f) const {
    for_each_contact_force_of_rows(dt, box, p, list, 0, list.rows(), f);
  }

  // When on, compute() collects the contacts that ended in that call.
  void set_record_events(bool on) { record_events_ = on; }
  const std::vector<ContactEvent>& ended_contacts() const { return events_; }

  // for_each_contact_force() over rows [row_begin, row_end) only: pairs
  // (i, j) with row_begin <= i < row_end (the observers' parts).
  template <class F>
  void for_each_contact_force_of_rows(double dt, const Box& box, const Particles& p,
                                      const NeighborList& list, std::size_t row_begin,
                                      std::size_t row_end, F&& f) const {
    with_law(params_.model, [&](auto law) {
      visit_contacts<decltype(law)>(dt, box, p, list, f, row_begin, row_end);
    });
  }

 private:
  template <class Law, class F>
  void visit_contacts(double dt, const Box& box, const Particles& p, const NeighborList& list,
                      F& f, std::size_t row_begin, std::size_t row_end) const {
    constexpr double d2 = units::kDiameter * units::kDiameter;
    row_end = std::min<std::size_t>(row_end, list.rows());
    for (auto i = static_cast<std::uint32_t>(row_begin); i < row_end; ++i) {
      for (std::uint32_t k = list.row_begin(i); k < list.row_end(i); ++k) {
        const std::uint32_t j = list.neighbor(k);
        const Vec3 rij = wrapped_delta(p.x[i], p.x[j], box.lx, box.ly);
        const double r2 = norm2(rij);
        if (r2 >= d2) continue;
        const double r = std::sqrt(r2);
        ContactInput c;
        c.n = rij * (1.0 / r);
        c.overlap = units::kDiameter - r;
        c.v_rel = p.v[i] - p.v[j];
        c.omega_sum = p.omega[i] + p.omega[j];
        c.m_eff = (p.frozen[i] || p.frozen[j]) ? units::kMass : 0.5 * units::kMass;
        Vec3 spring = list.springs()[k];
        f(ContactForce{i, j, rij, evaluate_contact<Law>(params_, kt_, dt, c, spring, false).force_i});
      }
    }
  }

  // A thread's batch of contacts.
  struct ThreadScratch {
    std::unique_ptr<ContactBatch> batch_storage;
    ContactBatch& batch() {
      if (!batch_storage) batch_storage = std::make_unique<ContactBatch>();
      return *batch_storage;
    }
  };
  // A block's halo of forces on particles past it, and what it found.
  struct BlockScratch {
    std::size_t begin = 0, end = 0;            // the block's particles
    std::size_t halo_begin = 0, halo_end = 0;  // particle range of the halo
    std::size_t pairs = 0;                     // listed pairs of its rows
    std::vector<Vec3> halo_f, halo_t;
    std::vector<ContactEvent> events;
    PairStats stats;
    double seconds = 0.0;  // its rows, running average over steps
    // The first block whose rows write into (halo) or read (partners) this
    // block's particles; its sums and kick wait for the rows of blocks
    // first_reader .. itself.
    int first_reader = 0;
    // compute()'s pass number once this block's rows are done.
    struct Done {
      std::atomic<std::uint64_t> pass{0};
      Done() = default;
      Done(const Done& o) : pass(o.pass.load(std::memory_order_relaxed)) {}
      Done& operator=(const Done& o) {
        pass.store(o.pass.load(std::memory_order_relaxed), std::memory_order_relaxed);
        return *this;
      }
    } rows_done;
  };
  void layout_blocks(const NeighborList& list, std::size_t n, int blocks);
  void assign_blocks(int threads);
  template <class Law>
  PairStats compute_with(double dt, std::int64_t step, const Box& box, Particles& p,
                         NeighborList& list, ThreadTeam* team, const Vec3& weight,
                         bool update_history, BlockFn after_block, void* ctx);

  ContactParams params_;
  double kt_;
  bool record_events_ = false;
  std::vector<ContactEvent> events_;
  std::vector<ThreadScratch> scratch_;
  std::vector<BlockScratch> blocks_;
  std::vector<int> thread_blocks_;  // thread t starts with blocks [tb[t], tb[t+1])
  WorkQueue rows_queue_, sums_queue_;  // blocks: their rows; their halo sums and kicks
  std::vector<double> block_work_;
  std::uint64_t pass_ = 0;  // team passes of compute(), stamps rows_done
  // What blocks_ was laid out for.
  std::int64_t layout_builds_ = -1;
  std::size_t layout_n_ = 0;
};

}  // namespace chute
