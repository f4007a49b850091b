// Contact laws as small evaluators. A law only says how the spring-dashpot
// forces scale with overlap (MODEL.md: f(delta) = 1 for Hooke, sqrt(delta/d)
// for Hertz); evaluate_contact() applies the common spring-dashpot, the
// tangential spring history and the Coulomb cap, and the one pair loop in
// pair_forces.cc calls it for every contact. A new law is a new struct here.
#pragma once

#include <cmath>

#include "core/contact_params.h"
#include "core/units.h"
#include "core/vec3.h"

namespace chute {

struct HookeLaw {
  static double scale(double /*overlap*/) { return 1.0; }
  // Elastic energy of the normal spring, integral of kn * delta.
  static double normal_energy(double kn, double overlap) { return 0.5 * kn * overlap * overlap; }
};

struct HertzLaw {
  static double scale(double overlap) { return std::sqrt(overlap / units::kDiameter); }
  // Integral of kn * delta^(3/2) / sqrt(d).
  static double normal_energy(double kn, double overlap) {
    return 0.4 * kn * overlap * overlap * std::sqrt(overlap / units::kDiameter);
  }
};

// Everything the evaluator needs to know about one touching pair.
struct ContactInput {
  Vec3 n;            // unit normal, from j to i
  double overlap;    // d - |r_ij| > 0
  Vec3 v_rel;        // v_i - v_j
  Vec3 omega_sum;    // omega_i + omega_j (equal radii d/2)
  double m_eff;      // m_i m_j / (m_i + m_j); m for a frozen partner
};

struct ContactOutput {
  Vec3 force_i;   // on i; j receives the opposite
  Vec3 torque;    // on i and on j alike: -(d/2) n x F_t
  double normal_force;  // signed magnitude along n (may be negative: the dashpot pulls)
};

// Updates the tangential spring in place (rotated into the current tangent
// plane, then advanced by v_t dt, then capped by Coulomb) and returns the
// forces. With advance = false the spring is taken as already current for
// this configuration (forces recomputed without a step in between). Matches LAMMPS pair gran/hooke/history for f = 1, except that the
// spring is rotated (magnitude kept) rather than projected.
template <class Law>
inline ContactOutput evaluate_contact(const ContactParams& p, double kt, double dt,
                                      const ContactInput& c, Vec3& spring,
                                      bool advance = true) {
  const Vec3& n = c.n;
  const double vn = dot(c.v_rel, n);
  const Vec3 vt = c.v_rel - vn * n - cross(units::kRadius * c.omega_sum, n);

  // Keep the spring in the tangent plane as the contact rolls: remove the
  // normal part and restore the length, i.e. rotate it with n.
  if (advance) {
    const double s2_old = norm2(spring);
    spring -= dot(spring, n) * n;
    const double s2_new = norm2(spring);
    if (s2_new > 0.0) spring *= std::sqrt(s2_old / s2_new);
    spring += vt * dt;
  }

  const double f = Law::scale(c.overlap);
  const double fn = f * (p.kn * c.overlap - p.gamma_n * c.m_eff * vn);
  const Vec3 damp_t = (p.gamma_t * c.m_eff) * vt;
  Vec3 ft = -f * (kt * spring + damp_t);

  // Coulomb: elastic slip. Shorten the spring so that |F_t| = mu |F_n|.
  const double ft_max = p.mu * std::abs(fn);
  const double ft2 = norm2(ft);
  if (ft2 > ft_max * ft_max) {
    const double ratio = ft_max / std::sqrt(ft2);
    ft *= ratio;
    if (kt > 0.0 && f > 0.0) {
      spring = (-1.0 / (f * kt)) * (ft + f * damp_t);
    } else {
      spring = Vec3{};
    }
  }

  ContactOutput out;
  out.force_i = fn * n + ft;
  out.torque = -units::kRadius * cross(n, ft);
  out.normal_force = fn;
  return out;
}

}  // namespace chute
