#include "core/pair_forces.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <type_traits>

#include "core/contact_law.h"
#include "core/thread_team.h"
#include "core/units.h"

namespace chute {

namespace {

std::size_t block_start(std::size_t n, int parts, int part) {
  return n * static_cast<std::size_t>(part) / static_cast<std::size_t>(parts);
}

// Where one thread's forces go: its own particles [begin, end) directly,
// later ones into the halo (indexed from `end`).
struct Sink {
  Vec3* f;
  Vec3* t;
  Vec3* halo_f;
  Vec3* halo_t;
  std::size_t end;
};

// The law over a batch, compiled for the baseline and, chosen at run time
// where the CPU has them, for AVX2 and AVX-512 (the same operations, so the
// same bits: the library is built with -ffp-contract=off). Not under
// ThreadSanitizer, whose instrumented ifunc resolvers run before its
// runtime is up and crash at load.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_THREAD__)
#define CHUTE_CLONES __attribute__((target_clones("default", "arch=x86-64-v3", "arch=x86-64-v4")))
#else
#define CHUTE_CLONES
#endif
CHUTE_CLONES void batch_hooke(const ContactParams& p, double kt, double dt, ContactBatch& b, int m) {
  evaluate_contacts<HookeLaw, true>(p, kt, dt, b, m);
}
CHUTE_CLONES void batch_hooke_fixed(const ContactParams& p, double kt, double dt, ContactBatch& b, int m) {
  evaluate_contacts<HookeLaw, false>(p, kt, dt, b, m);
}
CHUTE_CLONES void batch_hertz(const ContactParams& p, double kt, double dt, ContactBatch& b, int m) {
  evaluate_contacts<HertzLaw, true>(p, kt, dt, b, m);
}
CHUTE_CLONES void batch_hertz_fixed(const ContactParams& p, double kt, double dt, ContactBatch& b, int m) {
  evaluate_contacts<HertzLaw, false>(p, kt, dt, b, m);
}

// Squared separations of list entries [k0, k0 + count), whose rows are
// rows[0, count), minimum image, into r2: a loop of gathers and selects,
// vectorised in the clones.
CHUTE_CLONES void pair_distances(const std::uint32_t* __restrict rows,
                                 const std::uint32_t* __restrict neighbors,
                                 const Vec3* __restrict x, double lx, double ly, std::uint32_t k0,
                                 int count, double* __restrict r2) {
  const double hx = 0.5 * lx, hy = 0.5 * ly;
  const double* xs = &x[0].x;
  for (int q = 0; q < count; ++q) {
    const std::uint32_t i = rows[q], j = neighbors[k0 + q];
    double dx = xs[3 * i] - xs[3 * j], dy = xs[3 * i + 1] - xs[3 * j + 1];
    const double dz = xs[3 * i + 2] - xs[3 * j + 2];
    const double xm = dx - lx, xp = dx + lx, ym = dy - ly, yp = dy + ly;
    dx = dx > hx ? xm : (dx < -hx ? xp : dx);
    dy = dy > hy ? ym : (dy < -hy ? yp : dy);
    r2[q] = dx * dx + dy * dy + dz * dz;
  }
}

template <class Law, bool kAdvance>
void evaluate_batch(const ContactParams& p, double kt, double dt, ContactBatch& b, int m) {
  if constexpr (std::is_same_v<Law, HertzLaw>) {
    kAdvance ? batch_hertz(p, kt, dt, b, m) : batch_hertz_fixed(p, kt, dt, b, m);
  } else {
    kAdvance ? batch_hooke(p, kt, dt, b, m) : batch_hooke_fixed(p, kt, dt, b, m);
  }
}

// What the passes over one block of rows share.
struct RowsContext {
  const ContactParams* params;
  double kt, dt, lx, ly;
  std::int64_t step;
  const std::uint32_t* neighbors;
  Vec3* springs;
  std::uint8_t* open;
  ContactBirth* births;
  const Vec3* x;
  const Vec3* v;
  const Vec3* w;
  const std::uint8_t* frozen;
  Sink sink;
  std::int64_t with_base = 0, total = 0;
};

// Contacts [0, m) of the batch (list entries k, rows i, set by the caller): their separations
// again (the same operations as in the first pass, so the same bits),
// velocities and springs gathered; the law evaluated over the batch; forces,
// torques and springs scattered in list order.
template <class Law, bool kAdvance>
[[gnu::noinline]] void flush_batch(RowsContext& cx, ContactBatch& b, int m) {
  const Vec3* x = cx.x;
  const Vec3* v = cx.v;
  const Vec3* w = cx.w;
  std::int64_t with_base_count = 0;
  const std::uint8_t* frozen = cx.frozen;
  for (int c = 0; c < m; ++c) {
    const std::uint32_t k = b.k[c], j = cx.neighbors[k], i = b.i[c];
    b.j[c] = j;
    // The same operations as pair_distances(), so the same bits.
    const Vec3 rij = wrapped_delta(x[i], x[j], cx.lx, cx.ly);
    b.rx[c] = rij.x;
    b.ry[c] = rij.y;
    b.rz[c] = rij.z;
    b.r2[c] = norm2(rij);
    const Vec3 vj = v[j], wj = w[j], vi = v[i], wi = w[i];
    b.vx[c] = vi.x - vj.x;
    b.vy[c] = vi.y - vj.y;
    b.vz[c] = vi.z - vj.z;
    b.wx[c] = wi.x + wj.x;
    b.wy[c] = wi.y + wj.y;
    b.wz[c] = wi.z + wj.z;
    // A frozen partner has infinite mass: m_eff is the flowing sphere's.
    const bool with_base = (frozen[i] | frozen[j]) != 0;
    b.m_eff[c] = with_base ? units::kMass : 0.5 * units::kMass;
    with_base_count += with_base;
    const Vec3 s = cx.springs[k];
    b.sx[c] = s.x;
    b.sy[c] = s.y;
    b.sz[c] = s.z;
  }
  evaluate_batch<Law, kAdvance>(*cx.params, cx.kt, cx.dt, b, m);
  const Sink& sink = cx.sink;
  for (int c = 0; c < m; ++c) {
    const std::uint32_t i = b.i[c], j = b.j[c], k = b.k[c];
    if constexpr (kAdvance) {
      cx.springs[k] = Vec3{b.sx[c], b.sy[c], b.sz[c]};
      if (!cx.open[k]) {
        cx.open[k] = 1;
        cx.births[k] = {cx.step, x[j].z + 0.5 * b.rz[c]};
      }
    }
    const Vec3 fc{b.fx[c], b.fy[c], b.fz[c]};
    const Vec3 tc{b.tx[c], b.ty[c], b.tz[c]};
    sink.f[i] += fc;
    sink.t[i] += tc;
    if (j < sink.end) {
      sink.f[j] -= fc;
      sink.t[j] += tc;
    } else {
      sink.halo_f[j - sink.end] -= fc;
      sink.halo_t[j - sink.end] += tc;
    }
  }
  cx.with_base += with_base_count;
  cx.total += m;
}

// A contact of list entry k (row i) that no longer touches: it has ended
// and its spring goes. Rare, so kept out of the distance loop.
[[gnu::noinline]] void end_contact(RowsContext& cx, std::uint32_t k, std::uint32_t i,
                                   std::vector<ContactEvent>* events) {
  ContactBirth& birth = cx.births[k];
  if (events)
    events->push_back({birth.step(cx.step), cx.step, birth.z, (cx.frozen[i] | cx.frozen[cx.neighbors[k]]) != 0});
  cx.springs[k] = Vec3{};
  cx.open[k] = 0;
  birth = ContactBirth{};
}

// Rows [begin, end) of the list, in passes over batches of touching pairs,
// so that no branch depends on whether a pair touches: the distance of
// every listed pair, touching ones kept (branch-free compaction), then
// flush_batch() for each full batch. Every particle receives its
// contributions in list order, as a plain loop over the pairs would add
// them.
template <class Law, bool kAdvance>
PairStats pair_rows(const ContactParams& params, double kt, double dt, std::int64_t step,
                    const Box& box, const Particles& p, NeighborList& list, std::size_t begin,
                    std::size_t end, const Sink& sink, ContactBatch& b,
                    std::vector<ContactEvent>* events) {
  constexpr double d2 = units::kDiameter * units::kDiameter;
  constexpr int kCap = ContactBatch::kCapacity;
  RowsContext cx{&params, kt, dt, box.lx, box.ly, step, list.neighbors(), list.springs(),
                 list.open_flags(), list.births(), p.x.data(), p.v.data(), p.omega.data(),
                 p.frozen.data(), sink};
  const std::uint32_t* __restrict row = list.row_starts();
  const std::uint8_t* __restrict open = cx.open;
  std::uint32_t* __restrict bk = b.k;
  std::uint32_t* __restrict bi = b.i;
  int m = 0;
  // The pairs of these rows in chunks: their rows (expanded from the row
  // starts: the list keeps no row per pair), distances (vectorised), then
  // the touching ones kept without a branch on touching.
  constexpr int kChunk = 256;
  double r2[kChunk];
  std::uint32_t rows[kChunk];
  std::uint32_t starts[kChunk];
  const std::uint32_t k_end = row[end];
  // The row of pair k0: the last row starting at or before it.
  std::size_t i = begin;
  auto row_of_next = [&](std::uint32_t k) {
    while (i + 1 < end && row[i + 1] <= k) ++i;
  };
  for (std::uint32_t k0 = row[begin]; k0 < k_end; k0 += kChunk) {
    const int count = static_cast<int>(std::min<std::uint32_t>(kChunk, k_end - k0));
    row_of_next(k0);
    // Rows starting inside the chunk, counted where they start (empty
    // rows too, so that the running sum skips them), then summed: no
    // branch per row.
    std::fill(starts, starts + count, 0u);
    for (std::size_t r = i + 1; r < end && row[r] < k0 + static_cast<std::uint32_t>(count); ++r)
      ++starts[row[r] - k0];
    auto cur = static_cast<std::uint32_t>(i);
    for (int q = 0; q < count; ++q) {
      cur += starts[q];
      rows[q] = cur;
    }
    i = cur;
    pair_distances(rows, cx.neighbors, cx.x, box.lx, box.ly, k0, count, r2);
    for (int q = 0; q < count; ++q) {
      const std::uint32_t k = k0 + static_cast<std::uint32_t>(q);
      bk[m] = k;
      bi[m] = rows[q];
      const int touching = r2[q] < d2;
      if constexpr (kAdvance) {
        // One rare branch (a contact that has ended), not one on whether
        // the pair touches, which is a coin toss.
        const int ended = (touching ^ 1) & open[k];
        if (__builtin_expect(ended, 0)) end_contact(cx, k, rows[q], events);
      }
      m += touching;
      if (m == kCap) {
        flush_batch<Law, kAdvance>(cx, b, m);
        m = 0;
      }
    }
  }
  if (m > 0) flush_batch<Law, kAdvance>(cx, b, m);
  PairStats stats;
  stats.base_contacts = cx.with_base;
  stats.flowing_contacts = cx.total - cx.with_base;
  return stats;
}

template <class Law>
PairStats run_rows(const ContactParams& params, double kt, double dt, std::int64_t step,
                   const Box& box, const Particles& p, NeighborList& list, std::size_t begin,
                   std::size_t end, const Sink& sink, ContactBatch& b,
                   bool advance, std::vector<ContactEvent>* events) {
  return advance ? pair_rows<Law, true>(params, kt, dt, step, box, p, list, begin, end, sink, b,
                                        events)
                 : pair_rows<Law, false>(params, kt, dt, step, box, p, list, begin, end, sink, b,
                                         nullptr);
}

void init_forces(Particles& p, const Vec3& weight, std::size_t begin, std::size_t end) {
  for (std::size_t i = begin; i < end; ++i) {
    p.force[i] = p.frozen[i] ? Vec3{} : weight;
    p.torque[i] = Vec3{};
  }
}

}  // namespace

template <class Law>
PairStats PairForces::compute_with(double dt, std::int64_t step, const Box& box, Particles& p,
                                   NeighborList& list, ThreadTeam* team, const Vec3& weight,
                                   bool update_history, BlockFn after_block, void* ctx) {
  const std::size_t n = p.size();
  events_.clear();
  std::vector<ContactEvent>* events = record_events_ && update_history ? &events_ : nullptr;
  const int nt = team ? team->size() : 1;
  if (nt == 1) {
    init_forces(p, weight, 0, n);
    const Sink sink{p.force.data(), p.torque.data(), nullptr, nullptr, n};
    if (scratch_.empty()) scratch_.resize(1);
    const PairStats stats = run_rows<Law>(params_, kt_, dt, step, box, p, list, 0, n, sink,
                                          scratch_.front().batch(), update_history, events);
    if (after_block) after_block(ctx, 0, n);
    return stats;
  }

  const int nb = blocks(nt, n);
  scratch_.resize(static_cast<std::size_t>(nt));
  layout_blocks(list, n, nb);
  assign_blocks(nt);
  rows_queue_.deal(thread_blocks_.data(), nt);
  sums_queue_.deal_evenly(nb, nt);
  const std::uint64_t pass = ++pass_;
  team->run([&](int t) {
    ContactBatch& batch = scratch_[static_cast<std::size_t>(t)].batch();
    auto rows_of = [&](int q) {
      BlockScratch& s = blocks_[static_cast<std::size_t>(q)];
      const auto t0 = std::chrono::steady_clock::now();
      init_forces(p, weight, s.begin, s.end);
      std::fill(s.halo_f.begin(), s.halo_f.end(), Vec3{});
      std::fill(s.halo_t.begin(), s.halo_t.end(), Vec3{});
      s.events.clear();
      const Sink sink{p.force.data(), p.torque.data(), s.halo_f.data(), s.halo_t.data(), s.end};
      s.stats = run_rows<Law>(params_, kt_, dt, step, box, p, list, s.begin, s.end, sink, batch,
                              update_history, events ? &s.events : nullptr);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      s.seconds = s.seconds > 0.0 ? 0.8 * s.seconds + 0.2 * seconds : seconds;
      // Publishes the block's forces and halo to the thread that sums it.
      s.rows_done.pass.store(pass, std::memory_order_release);
    };
    for (int q; (q = rows_queue_.next(t)) >= 0;) rows_of(q);
    // The earlier blocks' halos over each block, in block order, and the
    // second half kick, in even shares like the drift's, each once the
    // rows that touch the block are done. Every row has been taken by a
    // running thread by now, so the wait ends, unless a member threw (out
    // of memory): then the rows may never come and the step is void.
    for (int q; (q = sums_queue_.next(t)) >= 0;) {
      const BlockScratch& s = blocks_[static_cast<std::size_t>(q)];
      for (int u = s.first_reader; u <= q; ++u)
        ThreadTeam::spin_until([&] {
          return blocks_[static_cast<std::size_t>(u)].rows_done.pass.load(std::memory_order_acquire) == pass ||
                 team->failed();
        });
      for (int u = 0; u < q; ++u) {
        const BlockScratch& h = blocks_[static_cast<std::size_t>(u)];
        const std::size_t lo = std::max(s.begin, h.halo_begin), hi = std::min(s.end, h.halo_end);
        for (std::size_t i = lo; i < hi; ++i) {
          p.force[i] += h.halo_f[i - h.halo_begin];
          p.torque[i] += h.halo_t[i - h.halo_begin];
        }
      }
      if (after_block) after_block(ctx, s.begin, s.end);
    }
  });
  PairStats total;
  for (const BlockScratch& s : blocks_) {
    total.flowing_contacts += s.stats.flowing_contacts;
    total.base_contacts += s.stats.base_contacts;
    if (events) events->insert(events->end(), s.events.begin(), s.events.end());
  }
  return total;
}

// Consecutive blocks per thread, about equal work each: the time each
// block's rows took (a running average), or before any is known its pairs
// plus four times its contacts. Which thread takes which block does not
// change the sums.
void PairForces::assign_blocks(int threads) {
  const int nb = static_cast<int>(blocks_.size());
  std::vector<double>& work = block_work_;
  work.resize(static_cast<std::size_t>(nb));
  bool timed = true;
  for (const BlockScratch& s : blocks_) timed = timed && s.seconds > 0.0;
  double total = 0.0;
  for (int q = 0; q < nb; ++q) {
    const BlockScratch& s = blocks_[static_cast<std::size_t>(q)];
    work[static_cast<std::size_t>(q)] =
        timed ? s.seconds
              : static_cast<double>(s.pairs) +
                    4.0 * static_cast<double>(s.stats.flowing_contacts + s.stats.base_contacts) + 1.0;
    total += work[static_cast<std::size_t>(q)];
  }
  thread_blocks_.assign(static_cast<std::size_t>(threads) + 1, nb);
  thread_blocks_[0] = 0;
  double sum = 0.0;
  int q = 0;
  for (int t = 1; t < threads; ++t) {
    const double target = total * t / threads;
    // Stop where the running sum is nearest the target, leaving a block
    // for each later thread.
    while (q < nb - (threads - t) &&
           std::abs(sum + work[static_cast<std::size_t>(q)] - target) < std::abs(sum - target)) {
      sum += work[static_cast<std::size_t>(q)];
      ++q;
    }
    q = std::max(q, thread_blocks_[static_cast<std::size_t>(t) - 1] + 1);
    thread_blocks_[static_cast<std::size_t>(t)] = q;
  }
}

int PairForces::blocks(int threads, std::size_t particles) {
  return ThreadTeam::chunks_for(threads, particles);
}

// Block bounds and halo ranges: up to the largest partner index of a
// block's rows (the last of each row, rows being sorted). Redone when the
// list has been rebuilt.
void PairForces::layout_blocks(const NeighborList& list, std::size_t n, int nb) {
  if (layout_builds_ == list.build_count() && layout_n_ == n &&
      blocks_.size() == static_cast<std::size_t>(nb))
    return;
  // New blocks start without timings; the same blocks keep theirs.
  if (layout_n_ != n || blocks_.size() != static_cast<std::size_t>(nb))
    blocks_.assign(static_cast<std::size_t>(nb), BlockScratch{});
  for (int q = 0; q < nb; ++q) {
    BlockScratch& s = blocks_[static_cast<std::size_t>(q)];
    s.begin = block_start(n, nb, q);
    s.end = block_start(n, nb, q + 1);
    std::size_t last = s.end;
    for (std::size_t i = s.begin; i < s.end; ++i)
      if (list.row_end(i) > list.row_begin(i))
        last = std::max<std::size_t>(last, list.neighbor(list.row_end(i) - 1) + 1);
    s.halo_begin = s.end;
    s.halo_end = last;
    s.pairs = list.row_begin(s.end) - list.row_begin(s.begin);
    s.halo_f.resize(last - s.end);
    s.halo_t.resize(last - s.end);
  }
  for (int q = 0; q < nb; ++q) {
    BlockScratch& s = blocks_[static_cast<std::size_t>(q)];
    s.first_reader = q;
    for (int u = 0; u < q; ++u)
      if (blocks_[static_cast<std::size_t>(u)].halo_end > s.begin) {
        s.first_reader = u;
        break;
      }
  }
  layout_builds_ = list.build_count();
  layout_n_ = n;
}

PairStats PairForces::compute(double dt, std::int64_t step, const Box& box, Particles& p,
                              NeighborList& list, ThreadTeam* team, const Vec3& weight,
                              bool update_history, BlockFn after_block, void* ctx) {
  return with_law(params_.model, [&](auto law) {
    return compute_with<decltype(law)>(dt, step, box, p, list, team, weight, update_history,
                                       after_block, ctx);
  });
}

void PairForces::contact_forces(double dt, const Box& box, const Particles& p,
                                const NeighborList& list, std::vector<ContactForce>& out) const {
  out.clear();
  for_each_contact_force(dt, box, p, list, [&](const ContactForce& c) { out.push_back(c); });
}

}  // namespace chute
