// Binary collisions against their analytic solutions (docs/model.md): the
// Hookean contact lasts t_col and restitutes e_n; a frozen partner has
// m_eff = m; friction caps the tangential impulse at mu times the normal one
// and sets the spin through torque = r x F.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <numbers>
#include <vector>

#include "collision_rig.h"

namespace chute {
namespace {

using testing::collide;
using testing::CollisionRecord;

ContactParams hooke(double kn, double restitution, double mu = 0.0,
                    ContactModel model = ContactModel::kHooke) {
  ContactParams p;
  p.model = model;
  p.kn = kn;
  p.gamma_n = ContactParams::gamma_n_for_restitution(kn, restitution);
  p.mu = mu;
  return p;
}

// Head-on: spheres approach along x at relative speed 2; `gap` sets where
// between two steps the contact begins.
CollisionRecord head_on(const ContactParams& p, double dt, double gap = 0.02) {
  return collide(p, dt, {10.0 - 0.5 - gap, 10.0, 10.0}, {1.0, 0.0, 0.0}, {10.5, 10.0, 10.0},
                 {-1.0, 0.0, 0.0}, false);
}

double restitution_of(const CollisionRecord& r) {
  return -(r.v0_after.x - r.v1_after.x) / (r.v0_before.x - r.v1_before.x);
}

// The worst errors over collisions that begin at different phases of the
// time step: the force jumps when a contact opens or closes, so a single
// collision's error depends on where in the step that happens.
struct WorstError {
  double duration = 0.0;     // |T - t_col|
  double restitution = 0.0;  // |e - e_n|
};
WorstError worst_head_on(const ContactParams& p, double dt, double e_n) {
  WorstError w;
  constexpr int kPhases = 64;
  for (int phase = 0; phase < kPhases; ++phase) {
    // Relative speed 2: a gap of 2 dt (1 + phase / kPhases) closes after
    // 1 + phase / kPhases steps.
    const CollisionRecord r = head_on(p, dt, 2.0 * dt * (1.0 + phase / double{kPhases}));
    w.duration = std::max(w.duration, std::abs(r.duration - p.collision_time()));
    w.restitution = std::max(w.restitution, std::abs(restitution_of(r) - e_n));
  }
  return w;
}

TEST(HookeanHeadOn, DurationAndRestitutionMatchTheFormulaOverSixDecadesOfStiffness) {
  for (double kn : {2e3, 2e4, 2e5, 2e6, 2e7, 2e8, 2e9}) {
    const ContactParams p = hooke(kn, 0.88);
    const double tcol = p.collision_time();
    const double dt = p.default_dt();
    const WorstError w = worst_head_on(p, dt, 0.88);
    const WorstError fine = worst_head_on(p, 0.5 * dt, 0.88);
    std::printf("kn %.0e: t_col %.6e, dt %.3e, worst |T - t_col| %.3f dt (%.3f dt at dt/2), "
                "worst |e - 0.88| %.5f (%.5f at dt/2)\n",
                kn, tcol, dt, w.duration / dt, fine.duration / dt, w.restitution, fine.restitution);
    EXPECT_LT(w.duration, dt) << "kn = " << kn;
    EXPECT_LT(w.restitution, 0.01 * 0.88) << "kn = " << kn;
    // Halving the step brings both closer to the analytic values.
    EXPECT_LT(fine.duration, w.duration) << "kn = " << kn;
    EXPECT_LT(fine.restitution, w.restitution) << "kn = " << kn;
  }
}

TEST(HookeanHeadOn, ElasticCollisionConservesKineticEnergyAndMomentum) {
  const ContactParams p = hooke(2e5, 1.0);
  const CollisionRecord r = head_on(p, p.default_dt());
  EXPECT_NEAR(restitution_of(r), 1.0, 1e-3);
  EXPECT_NEAR(r.v0_after.x + r.v1_after.x, 0.0, 1e-12);
}

TEST(HertzianHeadOn, ElasticDurationMatchesHertzTheory) {
  // F = kn delta^(3/2)/sqrt(d): delta_max = (5 m_eff v^2 / (4 kn))^(2/5),
  // duration = 2 (delta_max / v) * integral_0^1 (1 - x^(5/2))^(-1/2) dx.
  for (double kn : {2e3, 2e5, 2e7}) {
    ContactParams p = hooke(kn, 1.0);
    p.model = ContactModel::kHertz;
    const double v = 2.0, m_eff = 0.5;
    const double delta_max = std::pow(5.0 * m_eff * v * v / (4.0 * kn), 0.4);
    const double integral = 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
    const double expected = 2.0 * delta_max / v * integral;
    const double dt = p.default_dt();
    const CollisionRecord r = head_on(p, dt);
    std::printf("Hertz kn %.0e: duration %.6e, theory %.6e\n", kn, r.duration, expected);
    EXPECT_NEAR(r.duration, expected, dt) << "kn = " << kn;
    EXPECT_NEAR(restitution_of(r), 1.0, 1e-3) << "kn = " << kn;
  }
}

TEST(FrozenBase, DroppedSphereBouncesWithTheRestitutionOfMEffEqualM) {
  // The base sphere is infinitely heavy, so m_eff = m and the contact obeys
  // delta'' = -(kn/m) delta - gamma_n delta': t = pi (kn/m - gamma_n^2/4)^(-1/2)
  // and e = exp(-gamma_n t / 2), which differ from the pair values.
  for (ContactModel model : {ContactModel::kHooke}) {
    ContactParams p = hooke(2e5, 0.88);
    p.model = model;
    const double t_wall = std::numbers::pi / std::sqrt(p.kn - 0.25 * p.gamma_n * p.gamma_n);
    const double e_wall = std::exp(-0.5 * p.gamma_n * t_wall);
    const double dt = p.default_dt();
    // Dropped from 0.5 d above contact under vertical gravity.
    const CollisionRecord r = collide(p, dt, {5.0, 5.0, 11.5}, {}, {5.0, 5.0, 10.0}, {}, true,
                                      {0.0, 0.0, -1.0});
    const double e = -r.v0_after.z / r.v0_before.z;
    std::printf("base bounce: e %.5f (m_eff = m predicts %.5f; pair value 0.88), duration %.4e vs %.4e\n",
                e, e_wall, r.duration, t_wall);
    EXPECT_NEAR(r.v0_before.z, -1.0, 0.01);
    EXPECT_NEAR(e, e_wall, 0.01 * e_wall);
    EXPECT_NEAR(r.duration, t_wall, dt);
    EXPECT_EQ(r.v1_after, Vec3{});  // the base never moves
  }
}

struct Oblique {
  CollisionRecord rec;
  double slip_before, slip_after;  // tangential velocity of the contact points along t
};

// Sphere 0 comes in from -x with normal speed vn and tangential speed vt
// (along y) relative to sphere 1 at rest.
Oblique oblique(const ContactParams& p, double vn, double vt) {
  Oblique o;
  o.rec = collide(p, p.default_dt(), {10.0 - 0.5 - 1e-3, 10.0, 10.0}, {vn, vt, 0.0},
                  {10.5, 10.0, 10.0}, {}, false);
  const CollisionRecord& r = o.rec;
  const Vec3 n = r.n_at_impact;  // from 1 to 0
  auto slip = [&](const Vec3& v0, const Vec3& v1, const Vec3& w0, const Vec3& w1) {
    const Vec3 v = v0 - v1 - cross(units::kRadius * (w0 + w1), n);
    return v.y - dot(v, n) * n.y;
  };
  o.slip_before = slip(r.v0_before, r.v1_before, {}, {});
  o.slip_after = slip(r.v0_after, r.v1_after, r.omega0_after, r.omega1_after);
  return o;
}

// The friction tests run against both contact laws (one test body each).
constexpr ContactModel kBothLaws[] = {ContactModel::kHooke, ContactModel::kHertz};

TEST(ObliqueCollision, TangentialForceAndImpulseNeverExceedCoulomb) {
  for (ContactModel model : kBothLaws)
  for (double e_n : {1.0, 0.88}) {
    for (double ratio : {0.05, 0.3, 1.0, 3.0, 10.0}) {
      const ContactParams p = hooke(2e5, e_n, 0.5, model);
      const Oblique o = oblique(p, 1.0, ratio);
      const CollisionRecord& r = o.rec;
      // Per step: the cap holds to rounding.
      EXPECT_LE(r.max_ft_over_mu_fn, 1.0 + 1e-9) << "vt/vn " << ratio;
      // Over the collision: |J_t| <= mu * integral |F_n| dt (which equals the
      // normal impulse when the dashpot never pulls, e_n = 1).
      EXPECT_LE(norm(r.sum_ft_dt), p.mu * r.sum_abs_fn_dt * (1.0 + 1e-9)) << "vt/vn " << ratio;
      if (e_n == 1.0) {
        EXPECT_LE(norm(r.sum_ft_dt), p.mu * r.sum_fn_dt * (1.0 + 1e-9));
      }
    }
  }
}

TEST(ObliqueCollision, GrazingImpactSlidesSteepImpactSticks) {
  for (ContactModel model : kBothLaws) {
    const ContactParams p = hooke(2e5, 1.0, 0.5, model);
    // Grazing: slides throughout, so |J_t| = mu J_n and the slip keeps its sign.
    const Oblique graze = oblique(p, 1.0, 10.0);
    EXPECT_NEAR(norm(graze.rec.sum_ft_dt), p.mu * graze.rec.sum_fn_dt, 0.02 * p.mu * graze.rec.sum_fn_dt);
    EXPECT_GT(graze.slip_after * graze.slip_before, 0.0);
    EXPECT_LT(std::abs(graze.slip_after), std::abs(graze.slip_before));
    // Steep: the spring holds the contact; the tangential impulse stays well
    // below the Coulomb bound and the slip velocity reverses (the tangential
    // spring gives it back).
    const Oblique steep = oblique(p, 1.0, 0.05);
    EXPECT_LT(norm(steep.rec.sum_ft_dt), 0.5 * p.mu * steep.rec.sum_fn_dt);
    EXPECT_LT(steep.slip_after * steep.slip_before, 0.0);
  }
}

TEST(ObliqueCollision, SpinAgreesWithTheTangentialImpulse) {
  for (ContactModel model : kBothLaws)
  for (double ratio : {0.05, 1.0, 10.0}) {
    const ContactParams p = hooke(2e5, 0.88, 0.5, model);
    const Oblique o = oblique(p, 1.0, ratio);
    const CollisionRecord& r = o.rec;
    // The tangential force acts at the contact point -(d/2) n, so the spin
    // is the time integral of r x F_t over the collision divided by I.
    const Vec3 expected = (1.0 / units::kInertia) * r.sum_r_cross_ft_dt;
    const double scale = norm(expected);
    ASSERT_GT(scale, 0.0);
    EXPECT_LT(norm(r.omega0_after - expected), 1e-9 * scale) << "vt/vn " << ratio;
    // Equal radii: both spheres get the same torque.
    EXPECT_LT(norm(r.omega1_after - r.omega0_after), 1e-9 * scale) << "vt/vn " << ratio;
    // The same from the momentum change alone, I dw = -(d/2) n x J_t, with n
    // taken at impact: exact for a point contact whose normal turns little,
    // which holds within a few percent when the sphere slides little.
    if (ratio <= 1.0) {
      const Vec3 n = r.n_at_impact;
      const Vec3 j = units::kMass * (r.v0_after - r.v0_before);
      const Vec3 jt = j - dot(j, n) * n;
      const Vec3 from_momentum = (-units::kRadius / units::kInertia) * cross(n, jt);
      EXPECT_LT(norm(r.omega0_after - from_momentum), 0.03 * scale) << "vt/vn " << ratio;
    }
  }
}

}  // namespace
}  // namespace chute
