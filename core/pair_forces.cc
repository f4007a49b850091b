#include "core/pair_forces.h"

#include <algorithm>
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
// same bits: the library is built with -ffp-contract=off).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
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

template <class Law, bool kAdvance>
void evaluate_batch(const ContactParams& p, double kt, double dt, ContactBatch& b, int m) {
  if constexpr (std::is_same_v<Law, HertzLaw>) {
    kAdvance ? batch_hertz(p, kt, dt, b, m) : batch_hertz_fixed(p, kt, dt, b, m);
  } else {
    kAdvance ? batch_hooke(p, kt, dt, b, m) : batch_hooke_fixed(p, kt, dt, b, m);
  }
}

// Rows [begin, end) of the list, in three passes over batches of touching
// pairs, so that no branch depends on whether a pair touches: (1) the
// distance of every listed pair, touching ones kept (branch-free
// compaction), (2) their velocities and springs gathered, the law
// evaluated over the batch, (3) forces, torques and springs scattered in
// the order of the list. Every particle receives its contributions in the
// order of the list, as a plain loop over the pairs would add them.
template <class Law, bool kAdvance>
PairStats pair_rows(const ContactParams& params, double kt, double dt, std::int64_t step,
                    const Box& box, const Particles& p, NeighborList& list, std::size_t begin,
                    std::size_t end, const Sink& sink, ContactBatch& b,
                    std::vector<ContactEvent>* events) {
  constexpr double d2 = units::kDiameter * units::kDiameter;
  constexpr int kCap = ContactBatch::kCapacity;
  const std::uint32_t* row = list.row_starts();
  const std::uint32_t* nb = list.neighbors();
  Vec3* springs = list.springs();
  std::int64_t* births = list.birth_steps();
  double* birth_z = list.birth_zs();
  const Vec3* x = p.x.data();
  const Vec3* v = p.v.data();
  const Vec3* w = p.omega.data();
  const std::uint8_t* frozen = p.frozen.data();
  const double lx = box.lx, ly = box.ly;
  std::int64_t with_base_count = 0, total = 0;

  auto flush = [&](int m) {
    for (int c = 0; c < m; ++c) {
      const std::uint32_t i = b.i[c], j = b.j[c], k = b.k[c];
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
      const Vec3 s = springs[k];
      b.sx[c] = s.x;
      b.sy[c] = s.y;
      b.sz[c] = s.z;
    }
    evaluate_batch<Law, kAdvance>(params, kt, dt, b, m);
    for (int c = 0; c < m; ++c) {
      const std::uint32_t i = b.i[c], j = b.j[c], k = b.k[c];
      if constexpr (kAdvance) {
        springs[k] = Vec3{b.sx[c], b.sy[c], b.sz[c]};
        if (births[k] < 0) {
          births[k] = step;
          birth_z[k] = x[j].z + 0.5 * b.rz[c];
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
    total += m;
  };

  int m = 0;
  for (std::size_t i = begin; i < end; ++i) {
    const std::uint32_t k_begin = row[i], k_end = row[i + 1];
    const Vec3 xi = x[i];
    for (std::uint32_t k = k_begin; k < k_end; ++k) {
      const std::uint32_t j = nb[k];
      const Vec3 rij = wrapped_delta(xi, x[j], lx, ly);
      const double r2 = norm2(rij);
      b.rx[m] = rij.x;
      b.ry[m] = rij.y;
      b.rz[m] = rij.z;
      b.r2[m] = r2;
      b.i[m] = static_cast<std::uint32_t>(i);
      b.j[m] = j;
      b.k[m] = k;
      const bool touching = r2 < d2;
      if constexpr (kAdvance) {
        // Not touching: a contact that existed has ended; its spring goes.
        if (!touching && births[k] >= 0) {
          if (events) events->push_back({births[k], step, birth_z[k], (frozen[i] | frozen[j]) != 0});
          springs[k] = Vec3{};
          births[k] = -1;
          birth_z[k] = 0.0;
        }
      }
      m += touching;
      if (m == kCap) {
        flush(m);
        m = 0;
      }
    }
  }
  if (m > 0) flush(m);
  PairStats stats;
  stats.base_contacts = with_base_count;
  stats.flowing_contacts = total - with_base_count;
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

template <class Law>
void forces_of_contacts(const ContactParams& params, double kt, double dt, const Box& box,
                        const Particles& p, const NeighborList& list,
                        std::vector<PairForces::ContactForce>& out) {
  constexpr double d2 = units::kDiameter * units::kDiameter;
  out.clear();
  for (std::uint32_t i = 0; i < list.rows(); ++i) {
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
      out.push_back({i, j, rij, evaluate_contact<Law>(params, kt, dt, c, spring, false).force_i});
    }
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

  scratch_.resize(static_cast<std::size_t>(nt));
  // Halo of each block: up to the largest partner index of its rows (the
  // last of each row, rows being sorted).
  for (int t = 0; t < nt; ++t) {
    ThreadScratch& s = scratch_[static_cast<std::size_t>(t)];
    const std::size_t b = block_start(n, nt, t), e = block_start(n, nt, t + 1);
    std::size_t last = e;
    for (std::size_t i = b; i < e; ++i)
      if (list.row_end(i) > list.row_begin(i)) last = std::max<std::size_t>(last, list.neighbor(list.row_end(i) - 1) + 1);
    s.halo_begin = e;
    s.halo_end = last;
    s.halo_f.resize(last - e);
    s.halo_t.resize(last - e);
  }
  team->run([&](int t) {
    ThreadScratch& s = scratch_[static_cast<std::size_t>(t)];
    const std::size_t b = block_start(n, nt, t), e = block_start(n, nt, t + 1);
    init_forces(p, weight, b, e);
    std::fill(s.halo_f.begin(), s.halo_f.end(), Vec3{});
    std::fill(s.halo_t.begin(), s.halo_t.end(), Vec3{});
    s.events.clear();
    const Sink sink{p.force.data(), p.torque.data(), s.halo_f.data(), s.halo_t.data(), e};
    s.stats = run_rows<Law>(params_, kt_, dt, step, box, p, list, b, e, sink, s.batch(),
                            update_history, events ? &s.events : nullptr);
    team->barrier();
    // The earlier threads' halos over this block, in thread order.
    for (int u = 0; u < t; ++u) {
      const ThreadScratch& h = scratch_[static_cast<std::size_t>(u)];
      const std::size_t lo = std::max(b, h.halo_begin), hi = std::min(e, h.halo_end);
      for (std::size_t i = lo; i < hi; ++i) {
        p.force[i] += h.halo_f[i - h.halo_begin];
        p.torque[i] += h.halo_t[i - h.halo_begin];
      }
    }
    if (after_block) after_block(ctx, b, e);
  });
  PairStats total;
  for (const ThreadScratch& s : scratch_) {
    total.flowing_contacts += s.stats.flowing_contacts;
    total.base_contacts += s.stats.base_contacts;
    if (events) events->insert(events->end(), s.events.begin(), s.events.end());
  }
  return total;
}

PairStats PairForces::compute(double dt, std::int64_t step, const Box& box, Particles& p,
                              NeighborList& list, ThreadTeam* team, const Vec3& weight,
                              bool update_history, BlockFn after_block, void* ctx) {
  if (params_.model == ContactModel::kHertz)
    return compute_with<HertzLaw>(dt, step, box, p, list, team, weight, update_history,
                                  after_block, ctx);
  return compute_with<HookeLaw>(dt, step, box, p, list, team, weight, update_history,
                                after_block, ctx);
}

void PairForces::contact_forces(double dt, const Box& box, const Particles& p,
                                const NeighborList& list, std::vector<ContactForce>& out) const {
  if (params_.model == ContactModel::kHertz) {
    forces_of_contacts<HertzLaw>(params_, kt_, dt, box, p, list, out);
  } else {
    forces_of_contacts<HookeLaw>(params_, kt_, dt, box, p, list, out);
  }
}

}  // namespace chute
