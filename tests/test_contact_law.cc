// The batched contact kernel (evaluate_contacts, what the pair loop runs)
// against the scalar reference kernel (evaluate_contact, the law as
// written in docs/model.md), contact by contact: the same bits for both
// laws, both spring frames, with and without advancing the springs, over
// contacts that stick and contacts that slip. And with_law(), the one
// chooser of a law. (tests/test_pair_forces.cc checks the whole pair loop
// against a brute-force sum of the reference kernel.)
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <ostream>
#include <string>
#include <type_traits>
#include <vector>

#include "core/contact_law.h"
#include "core/rng.h"
#include "core/units.h"

namespace chute {

void PrintTo(const Vec3& v, std::ostream* os) { *os << "(" << v.x << ", " << v.y << ", " << v.z << ")"; }

namespace {

constexpr double kDt = 1e-4;

// The default stiffness and friction with both dashpots on, so that every
// term of the force is exercised.
ContactParams params_for(ContactModel model, SpringFrame frame) {
  ContactParams c;
  c.model = model;
  c.spring_frame = frame;
  c.gamma_n = ContactParams::gamma_n_for_restitution(c.kn, 0.88);
  c.gamma_t = 0.5 * c.gamma_n;
  return c;
}

// One touching pair as the pair loop holds it (r_ij, not yet n).
struct Pair {
  Vec3 r, v_rel, omega_sum, spring;
  double m_eff;
};

// Overlaps up to 5% of d in random directions, random relative motion and
// spin, springs absent, small (sticking) or long (slipping) and not in the
// tangent plane (so that rotating or projecting them matters).
std::vector<Pair> random_pairs(std::uint64_t seed, int count) {
  Rng rng(seed);
  std::vector<Pair> out;
  for (int c = 0; c < count; ++c) {
    Vec3 dir{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
    dir *= 1.0 / norm(dir);
    Pair p;
    p.r = dir * (units::kDiameter - rng.uniform(1e-5, 0.05));
    p.v_rel = {rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
    p.omega_sum = {rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5)};
    const double s = c % 3 == 0 ? 0.0 : (c % 3 == 1 ? 1e-4 : 0.05);
    p.spring = {rng.uniform(-s, s), rng.uniform(-s, s), rng.uniform(-s, s)};
    p.m_eff = c % 4 == 0 ? units::kMass : 0.5 * units::kMass;  // a frozen partner, or not
    out.push_back(p);
  }
  return out;
}

// The reference kernel's input for a pair, computed as the batched kernel
// computes it from r_ij.
ContactInput reference_input(const Pair& p) {
  const double r = std::sqrt(norm2(p.r));
  ContactInput in;
  in.n = p.r * (1.0 / r);
  in.overlap = units::kDiameter - r;
  in.v_rel = p.v_rel;
  in.omega_sum = p.omega_sum;
  in.m_eff = p.m_eff;
  return in;
}

void load(ContactBatch& b, int c, const Pair& p) {
  b.rx[c] = p.r.x, b.ry[c] = p.r.y, b.rz[c] = p.r.z;
  b.r2[c] = norm2(p.r);
  b.vx[c] = p.v_rel.x, b.vy[c] = p.v_rel.y, b.vz[c] = p.v_rel.z;
  b.wx[c] = p.omega_sum.x, b.wy[c] = p.omega_sum.y, b.wz[c] = p.omega_sum.z;
  b.m_eff[c] = p.m_eff;
  b.sx[c] = p.spring.x, b.sy[c] = p.spring.y, b.sz[c] = p.spring.z;
}

struct Case {
  ContactModel model;
  SpringFrame frame;
  bool advance;
};

std::string describe(const Case& c) {
  return std::string(c.model == ContactModel::kHertz ? "Hertz" : "Hooke") +
         (c.frame == SpringFrame::kRotate ? "Rotate" : "Project") + (c.advance ? "Advance" : "Fixed");
}
void PrintTo(const Case& c, std::ostream* os) { *os << describe(c); }

class BatchedKernel : public ::testing::TestWithParam<Case> {};

TEST_P(BatchedKernel, GivesTheReferenceKernelsBits) {
  const Case& tc = GetParam();
  const ContactParams params = params_for(tc.model, tc.frame);
  const double kt = params.kt();
  // Fewer than a full batch: the kernel must stop at m.
  const int m = ContactBatch::kCapacity - 7;
  const std::vector<Pair> pairs = random_pairs(11, m);
  auto batch = std::make_unique<ContactBatch>();
  for (int c = 0; c < ContactBatch::kCapacity; ++c) batch->fx[c] = -7.0;  // untouched past m
  for (int c = 0; c < m; ++c) load(*batch, c, pairs[static_cast<std::size_t>(c)]);
  with_law(tc.model, [&](auto law) {
    using Law = decltype(law);
    if (tc.advance) {
      evaluate_contacts<Law, true>(params, kt, kDt, *batch, m);
    } else {
      evaluate_contacts<Law, false>(params, kt, kDt, *batch, m);
    }
  });

  int slipping = 0, sticking = 0;
  for (int c = 0; c < m; ++c) {
    SCOPED_TRACE("contact " + std::to_string(c));
    const Pair& p = pairs[static_cast<std::size_t>(c)];
    Vec3 spring = p.spring;
    const ContactOutput ref = with_law(tc.model, [&](auto law) {
      return evaluate_contact<decltype(law)>(params, kt, kDt, reference_input(p), spring, tc.advance);
    });
    const ContactBatch& b = *batch;
    EXPECT_EQ((Vec3{b.fx[c], b.fy[c], b.fz[c]}), ref.force_i);
    EXPECT_EQ((Vec3{b.tx[c], b.ty[c], b.tz[c]}), ref.torque);
    // The batched kernel writes the springs only when it advances them.
    EXPECT_EQ((Vec3{b.sx[c], b.sy[c], b.sz[c]}), tc.advance ? spring : p.spring);
    const Vec3 n = reference_input(p).n;
    const double ft = norm(ref.force_i - ref.normal_force * n);
    const double cap = params.mu * std::abs(ref.normal_force);
    ++(std::abs(ft - cap) <= 1e-9 * cap ? slipping : sticking);
  }
  for (int c = m; c < ContactBatch::kCapacity; ++c) EXPECT_EQ(batch->fx[c], -7.0) << "entry " << c;
  // Both branches of the Coulomb cap were exercised.
  EXPECT_GT(slipping, 10);
  EXPECT_GT(sticking, 10);
}

INSTANTIATE_TEST_SUITE_P(
    Laws, BatchedKernel,
    ::testing::Values(Case{ContactModel::kHooke, SpringFrame::kRotate, true},
                      Case{ContactModel::kHooke, SpringFrame::kProject, true},
                      Case{ContactModel::kHooke, SpringFrame::kRotate, false},
                      Case{ContactModel::kHertz, SpringFrame::kRotate, true},
                      Case{ContactModel::kHertz, SpringFrame::kProject, true},
                      Case{ContactModel::kHertz, SpringFrame::kRotate, false}),
    [](const ::testing::TestParamInfo<Case>& param_info) { return describe(param_info.param); });

TEST(WithLaw, PicksTheLawOfTheModel) {
  auto is_hertz = [](auto law) { return std::is_same_v<decltype(law), HertzLaw>; };
  EXPECT_TRUE(with_law(ContactModel::kHertz, is_hertz));
  EXPECT_FALSE(with_law(ContactModel::kHooke, is_hertz));
  // f(delta): sqrt(delta/d) for Hertz, 1 for Hooke.
  auto scale = [](auto law) { return law.scale(0.04 * units::kDiameter); };
  EXPECT_DOUBLE_EQ(with_law(ContactModel::kHertz, scale), 0.2);
  EXPECT_EQ(with_law(ContactModel::kHooke, scale), 1.0);
}

}  // namespace
}  // namespace chute
