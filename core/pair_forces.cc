#include "core/pair_forces.h"

#include <omp.h>

#include <algorithm>

#include "core/contact_law.h"
#include "core/units.h"

namespace chute {

namespace {

// Rows [begin, end) of the list; forces and torques summed into f and t.
template <class Law>
PairStats pair_rows(const ContactParams& params, double kt, double dt, std::int64_t step,
                    const Box& box, const Particles& p, NeighborList& list, std::size_t begin,
                    std::size_t end, bool update_history, Vec3* f, Vec3* t,
                    std::vector<ContactEvent>* events) {
  constexpr double d2 = units::kDiameter * units::kDiameter;
  PairStats stats;
  for (std::size_t i = begin; i < end; ++i) {
    const Vec3 xi = p.x[i];
    for (std::uint32_t k = list.row_begin(i); k < list.row_end(i); ++k) {
      const std::uint32_t j = list.neighbor(k);
      ContactHistory& h = list.history(k);
      const Vec3 rij = box.delta(xi, p.x[j]);
      const double r2 = norm2(rij);
      if (r2 >= d2) {
        // Not touching: a contact that existed has ended; its spring goes.
        if (update_history && h.birth_step >= 0) {
          if (events) events->push_back({h.birth_step, step, h.birth_z, p.frozen[i] || p.frozen[j] != 0});
          h = ContactHistory{};
        }
        continue;
      }
      const bool with_base = p.frozen[i] || p.frozen[j];
      const double r = std::sqrt(r2);
      ContactInput c;
      c.n = rij * (1.0 / r);
      c.overlap = units::kDiameter - r;
      c.v_rel = p.v[i] - p.v[j];
      c.omega_sum = p.omega[i] + p.omega[j];
      // A frozen partner has infinite mass: m_eff is the flowing sphere's.
      c.m_eff = with_base ? units::kMass : 0.5 * units::kMass;
      Vec3 spring = h.spring;
      const ContactOutput out = evaluate_contact<Law>(params, kt, dt, c, spring, update_history);
      if (update_history) {
        h.spring = spring;
        if (h.birth_step < 0) {
          h.birth_step = step;
          h.birth_z = p.x[j].z + 0.5 * rij.z;
        }
      }
      f[i] += out.force_i;
      f[j] -= out.force_i;
      t[i] += out.torque;
      t[j] += out.torque;
      if (with_base) {
        ++stats.base_contacts;
      } else {
        ++stats.flowing_contacts;
      }
    }
  }
  return stats;
}

template <class Law>
PairStats compute_with(const ContactParams& params, double kt, double dt, std::int64_t step,
                       const Box& box, Particles& p, NeighborList& list, int threads,
                       bool update_history, std::vector<std::vector<Vec3>>& tf,
                       std::vector<std::vector<Vec3>>& tt, std::vector<ContactEvent>* events,
                       std::vector<std::vector<ContactEvent>>& thread_events) {
  const std::size_t n = p.size();
  if (events) events->clear();
  if (threads <= 1) {
    return pair_rows<Law>(params, kt, dt, step, box, p, list, 0, n, update_history,
                          p.force.data(), p.torque.data(), events);
  }
  tf.resize(static_cast<std::size_t>(threads));
  tt.resize(static_cast<std::size_t>(threads));
  thread_events.resize(static_cast<std::size_t>(threads));
  std::vector<PairStats> stats(static_cast<std::size_t>(threads));
  int used_threads = threads;
#pragma omp parallel num_threads(threads)
  {
    const int tid = omp_get_thread_num();
    const int nt = omp_get_num_threads();
    auto& f = tf[static_cast<std::size_t>(tid)];
    auto& t = tt[static_cast<std::size_t>(tid)];
    if (tid == 0) used_threads = nt;
    f.assign(n, Vec3{});
    t.assign(n, Vec3{});
    auto& ev = thread_events[static_cast<std::size_t>(tid)];
    ev.clear();
    // Equal blocks of rows: the partition, hence the order of summation,
    // must not depend on the list's contents (see the header).
    auto row_at = [&](int k) { return n * static_cast<std::size_t>(k) / static_cast<std::size_t>(nt); };
    stats[static_cast<std::size_t>(tid)] =
        pair_rows<Law>(params, kt, dt, step, box, p, list, row_at(tid), row_at(tid + 1),
                       update_history, f.data(), t.data(), events ? &ev : nullptr);
#pragma omp barrier
    // Reduce: each thread owns a slice of particles and sums the buffers
    // in thread order.
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < nt; ++k) {
        p.force[i] += tf[static_cast<std::size_t>(k)][i];
        p.torque[i] += tt[static_cast<std::size_t>(k)][i];
      }
    }
  }
  if (events)
    for (int k = 0; k < used_threads; ++k)
      events->insert(events->end(), thread_events[static_cast<std::size_t>(k)].begin(),
                     thread_events[static_cast<std::size_t>(k)].end());
  PairStats total;
  for (const auto& s : stats) {
    total.flowing_contacts += s.flowing_contacts;
    total.base_contacts += s.base_contacts;
  }
  return total;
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
      const Vec3 rij = box.delta(p.x[i], p.x[j]);
      const double r2 = norm2(rij);
      if (r2 >= d2) continue;
      const double r = std::sqrt(r2);
      ContactInput c;
      c.n = rij * (1.0 / r);
      c.overlap = units::kDiameter - r;
      c.v_rel = p.v[i] - p.v[j];
      c.omega_sum = p.omega[i] + p.omega[j];
      c.m_eff = (p.frozen[i] || p.frozen[j]) ? units::kMass : 0.5 * units::kMass;
      Vec3 spring = list.history(k).spring;
      out.push_back({i, j, rij, evaluate_contact<Law>(params, kt, dt, c, spring, false).force_i});
    }
  }
}

}  // namespace

void PairForces::contact_forces(double dt, const Box& box, const Particles& p,
                                const NeighborList& list, std::vector<ContactForce>& out) const {
  if (params_.model == ContactModel::kHertz) {
    forces_of_contacts<HertzLaw>(params_, kt_, dt, box, p, list, out);
  } else {
    forces_of_contacts<HookeLaw>(params_, kt_, dt, box, p, list, out);
  }
}

PairStats PairForces::compute(double dt, std::int64_t step, const Box& box, Particles& p,
                              NeighborList& list, int threads, bool update_history) {
  switch (params_.model) {
    case ContactModel::kHertz:
      return compute_with<HertzLaw>(params_, kt_, dt, step, box, p, list, threads,
                                    update_history, thread_force_, thread_torque_,
                                    record_events_ ? &events_ : nullptr, thread_events_);
    case ContactModel::kHooke:
    default:
      return compute_with<HookeLaw>(params_, kt_, dt, step, box, p, list, threads,
                                    update_history, thread_force_, thread_torque_,
                                    record_events_ ? &events_ : nullptr, thread_events_);
  }
}

}  // namespace chute
