// The optimised pair loop (batched, vectorised, threaded with halos)
// against a plain reference: every pair of a random dense configuration
// by brute force (O(N^2), minimum image), the same scalar evaluator
// (evaluate_contact), forces summed pair by pair in index order. Both
// contact laws, with friction that slips, open contacts carried in from a
// previous step, and contacts that end.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "core/contact_law.h"
#include "core/neighbor_list.h"
#include "core/pair_forces.h"
#include "core/rng.h"
#include "core/thread_team.h"
#include "core/units.h"

namespace chute {

// Readable failures.
void PrintTo(const Vec3& v, std::ostream* os) { *os << "(" << v.x << ", " << v.y << ", " << v.z << ")"; }

namespace {

constexpr double kDt = 1e-4;
constexpr std::int64_t kStep = 1000;

struct Config {
  Box box;
  Particles p;
};

// A jittered cubic lattice slightly tighter than d: about half the listed
// pairs touch, overlaps up to a few percent of d. The lowest layer is
// frozen (a base); velocities and spins random. Shuffled, so that the list
// is not in lattice order.
Config dense_configuration(std::uint64_t seed, int nx, int ny, int nz) {
  Rng rng(seed);
  const double a = 0.99;
  Config c;
  c.box = Box{nx * a, ny * a};
  std::vector<std::array<double, 3>> sites;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) sites.push_back({x * a, y * a, z * a});
  for (std::size_t k = sites.size(); k > 1; --k)
    std::swap(sites[k - 1], sites[static_cast<std::size_t>(rng.uniform(0.0, 1.0) * static_cast<double>(k)) % k]);
  for (const auto& s : sites) {
    const bool frozen = s[2] == 0.0;
    const Vec3 x = c.box.wrap({s[0] + rng.uniform(-0.03, 0.03), s[1] + rng.uniform(-0.03, 0.03),
                               s[2] + rng.uniform(-0.03, 0.03)});
    c.p.add(x, {rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)}, frozen);
    if (!frozen) c.p.omega.back() = {rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5)};
  }
  return c;
}

ContactParams params_for(ContactModel model) {
  ContactParams c;
  c.model = model;
  c.kn = 2e5;
  c.gamma_n = 50.0;
  c.gamma_t = 20.0;
  c.mu = 0.3;
  return c;
}

// Springs for a random two thirds of the listed pairs, touching or not (a
// contact open at the previous step may have just separated), some long
// enough to slip.
void seed_history(NeighborList& list, std::uint64_t seed) {
  Rng rng(seed);
  for (std::uint32_t i = 0; i < list.rows(); ++i)
    for (std::uint32_t k = list.row_begin(i); k < list.row_end(i); ++k) {
      if (rng.uniform() < 1.0 / 3.0) continue;
      ContactHistory h;
      const double s = rng.uniform() < 0.2 ? 0.05 : 1e-3;
      h.spring = {rng.uniform(-s, s), rng.uniform(-s, s), rng.uniform(-s, s)};
      h.birth_step = kStep - 1 - static_cast<std::int64_t>(rng.uniform(0, 50));
      h.birth_z = rng.uniform(0, 5);
      ASSERT_TRUE(list.set_history(i, list.neighbor(k), h));
    }
}

struct Result {
  std::vector<Vec3> force, torque;
  std::vector<double> scale;  // per particle: weight plus the sum of |contact force|
  PairStats stats;
  std::size_t ended = 0;
};

// The listed history of pair (i, j), i < j, or null.
std::optional<ContactHistory> listed(const NeighborList& list, std::uint32_t i, std::uint32_t j) {
  for (std::uint32_t k = list.row_begin(i); k < list.row_end(i); ++k)
    if (list.neighbor(k) == j) return list.history(k, kStep);
  return std::nullopt;
}

// The scalar law for pair (i, j) of the configuration, spring advanced.
ContactOutput reference_contact(const Config& c, const ContactParams& params, std::uint32_t i,
                                std::uint32_t j, Vec3& spring) {
  const Particles& p = c.p;
  const Vec3 rij = c.box.delta(p.x[i], p.x[j]);
  const double dist = norm(rij);
  ContactInput in;
  in.n = rij * (1.0 / dist);
  in.overlap = units::kDiameter - dist;
  in.v_rel = p.v[i] - p.v[j];
  in.omega_sum = p.omega[i] + p.omega[j];
  in.m_eff = (p.frozen[i] || p.frozen[j]) ? units::kMass : 0.5 * units::kMass;
  return params.model == ContactModel::kHertz
             ? evaluate_contact<HertzLaw>(params, params.kt(), kDt, in, spring, true)
             : evaluate_contact<HookeLaw>(params, params.kt(), kDt, in, spring, true);
}

bool touching(const Config& c, std::uint32_t i, std::uint32_t j) {
  return norm(c.box.delta(c.p.x[i], c.p.x[j])) < units::kDiameter;
}

Result reference(const Config& c, const ContactParams& params, const NeighborList& list,
                 const Vec3& weight) {
  const Particles& p = c.p;
  const auto n = static_cast<std::uint32_t>(p.size());
  Result r;
  r.force.assign(n, Vec3{});
  r.torque.assign(n, Vec3{});
  r.scale.assign(n, norm(weight));
  for (std::size_t i = 0; i < n; ++i)
    if (!p.frozen[i]) r.force[i] = weight;
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::uint32_t j = i + 1; j < n; ++j) {
      if (p.frozen[i] && p.frozen[j]) continue;
      const std::optional<ContactHistory> h = listed(list, i, j);
      if (!touching(c, i, j)) {
        if (h && h->birth_step >= 0) ++r.ended;
        continue;
      }
      EXPECT_TRUE(h.has_value()) << "touching pair " << i << "-" << j << " not listed";
      Vec3 spring = h ? h->spring : Vec3{};
      const ContactOutput o = reference_contact(c, params, i, j, spring);
      r.force[i] += o.force_i;
      r.force[j] -= o.force_i;
      r.torque[i] += o.torque;
      r.torque[j] += o.torque;
      r.scale[i] += norm(o.force_i);
      r.scale[j] += norm(o.force_i);
      ++(p.frozen[i] || p.frozen[j] ? r.stats.base_contacts : r.stats.flowing_contacts);
    }
  return r;
}

// The spring the reference leaves in pair (i, j): advanced if touching,
// gone otherwise.
Vec3 reference_spring(const Config& c, const ContactParams& params, std::uint32_t i,
                      std::uint32_t j, const ContactHistory& before) {
  if (!touching(c, i, j)) return {};
  Vec3 spring = before.spring;
  reference_contact(c, params, i, j, spring);
  return spring;
}

class PairLoop : public ::testing::TestWithParam<ContactModel> {};

TEST_P(PairLoop, MatchesABruteForceReferenceOnRandomDenseConfigurations) {
  const Vec3 weight{0.4, 0.0, -0.9};
  for (SpringFrame frame : {SpringFrame::kRotate, SpringFrame::kProject}) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      ContactParams params = params_for(GetParam());
      params.spring_frame = frame;
      SCOPED_TRACE(frame == SpringFrame::kRotate ? "spring rotated" : "spring projected");
      const Config c = dense_configuration(seed, 9, 8, 10);
      for (int threads : {1, 2, 3}) {
        NeighborList list(0.1);
        list.build(c.p, c.box);
        seed_history(list, seed + 100);
        std::vector<ContactHistory> before;
        for (std::uint32_t k = 0; k < list.pair_count(); ++k) before.push_back(list.history(k, kStep));
        const Result ref = reference(c, params, list, weight);
        ASSERT_GT(ref.stats.flowing_contacts, static_cast<std::int64_t>(c.p.size()));
        ASSERT_GT(ref.stats.base_contacts, 0);
        ASSERT_GT(ref.ended, 0u);

        Particles p = c.p;
        PairForces pair(params);
        pair.set_record_events(true);
        ThreadTeam team(threads);
        const PairStats stats =
            pair.compute(kDt, kStep, c.box, p, list, threads > 1 ? &team : nullptr, weight, true);
        EXPECT_EQ(stats.flowing_contacts, ref.stats.flowing_contacts);
        EXPECT_EQ(stats.base_contacts, ref.stats.base_contacts);
        EXPECT_EQ(pair.ended_contacts().size(), ref.ended);

        double worst = 0.0;
        for (std::size_t i = 0; i < p.size(); ++i) {
          worst = std::max(worst, norm(p.force[i] - ref.force[i]) / ref.scale[i]);
          worst = std::max(worst, norm(p.torque[i] - ref.torque[i]) / ref.scale[i]);
          // One thread adds the same terms in the same order as the
          // reference: the same bits.
          if (threads == 1) {
            EXPECT_EQ(p.force[i], ref.force[i]) << "particle " << i;
            EXPECT_EQ(p.torque[i], ref.torque[i]) << "particle " << i;
          }
        }
        EXPECT_LT(worst, 1e-12) << "seed " << seed << ", " << threads << " threads";

        // Springs advanced, births stamped, ended contacts cleared.
        for (std::uint32_t i = 0; i < list.rows(); ++i)
          for (std::uint32_t k = list.row_begin(i); k < list.row_end(i); ++k) {
            const std::uint32_t j = list.neighbor(k);
            const ContactHistory h = list.history(k, kStep);
            EXPECT_EQ(h.spring, reference_spring(c, params, i, j, before[k]));
            if (!touching(c, i, j)) {
              EXPECT_EQ(h.birth_step, -1);
            } else if (before[k].birth_step >= 0) {
              EXPECT_EQ(h.birth_step, before[k].birth_step);
            } else {
              EXPECT_EQ(h.birth_step, kStep);
            }
          }
      }
    }
  }
}

// The spring of a contact whose normal has turned since the last step:
// kProject drops its normal part (LAMMPS gran/hooke/history: shear -=
// (shear . n) n), kRotate keeps its length; then both add v_t dt. A
// sticking contact (mu large) so that Coulomb does not touch it.
TEST(SpringFrame, ProjectDropsTheNormalPartRotateKeepsTheLength) {
  ContactParams params = params_for(ContactModel::kHooke);
  params.mu = 1e6;
  ContactInput in;
  in.n = Vec3{0.0, 0.0, 1.0};
  in.overlap = 1e-3;
  in.v_rel = Vec3{0.3, -0.2, 0.0};
  in.omega_sum = Vec3{};
  in.m_eff = 0.5;
  const Vec3 before{2e-4, 1e-4, 5e-5};  // left from a normal that has since turned
  const Vec3 vt_dt = in.v_rel * kDt;
  Vec3 projected = before, rotated = before;
  params.spring_frame = SpringFrame::kProject;
  evaluate_contact<HookeLaw>(params, params.kt(), kDt, in, projected, true);
  params.spring_frame = SpringFrame::kRotate;
  evaluate_contact<HookeLaw>(params, params.kt(), kDt, in, rotated, true);
  const Vec3 tangent{before.x, before.y, 0.0};
  EXPECT_EQ(projected, tangent + vt_dt);
  const Vec3 kept = tangent * (norm(before) / norm(tangent));
  EXPECT_LT(norm(rotated - (kept + vt_dt)), 1e-18);
  EXPECT_GT(norm(rotated), norm(projected));
}

// Recomputing without advancing (set-up, restart) reads the springs and
// leaves them alone.
TEST_P(PairLoop, WithoutUpdateTheHistoryIsUntouched) {
  const ContactParams params = params_for(GetParam());
  const Config c = dense_configuration(7, 8, 8, 8);
  NeighborList list(0.1);
  list.build(c.p, c.box);
  seed_history(list, 9);
  std::vector<ContactHistory> before;
  for (std::uint32_t k = 0; k < list.pair_count(); ++k) before.push_back(list.history(k, kStep));
  Particles p = c.p;
  PairForces pair(params);
  ThreadTeam team(2);
  pair.compute(kDt, kStep, c.box, p, list, &team, Vec3{}, false);
  for (std::uint32_t k = 0; k < list.pair_count(); ++k) {
    EXPECT_EQ(list.history(k, kStep).spring, before[k].spring);
    EXPECT_EQ(list.history(k, kStep).birth_step, before[k].birth_step);
  }
  // And the forces are those of the unchanged springs.
  std::vector<PairForces::ContactForce> contacts;
  pair.contact_forces(kDt, c.box, p, list, contacts);
  std::vector<Vec3> f(p.size());
  for (const auto& cf : contacts) {
    f[cf.i] += cf.force_i;
    f[cf.j] -= cf.force_i;
  }
  for (std::size_t i = 0; i < p.size(); ++i)
    EXPECT_LT(norm(p.force[i] - f[i]), 1e-9 * std::max(1.0, norm(f[i])));
}

INSTANTIATE_TEST_SUITE_P(Laws, PairLoop, ::testing::Values(ContactModel::kHooke, ContactModel::kHertz),
                         [](const auto& param_info) {
                           return param_info.param == ContactModel::kHertz ? std::string("Hertz") : std::string("Hooke");
                         });

}  // namespace
}  // namespace chute
