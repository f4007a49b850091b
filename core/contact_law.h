// Contact laws as small evaluators. A law only says how the spring-dashpot
// forces scale with overlap (docs/model.md: f(delta) = 1 for Hooke,
// sqrt(delta/d) for Hertz); with_law() is the one place that picks the law
// of a ContactModel. The force of one contact is written twice:
// evaluate_contact(), the scalar reference kernel, which states the model
// (the common spring-dashpot, the tangential spring history and the Coulomb
// cap) one contact at a time, and evaluate_contacts(), the batched kernel
// that the pair loop in pair_forces.cc runs, the same operations without
// branches so that they vectorise. tests/test_contact_law.cc holds the
// batched kernel to the reference for both laws. A new law is a new struct
// here and a case in with_law().
#pragma once

#include <cmath>
#include <cstdint>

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

// Calls f(HookeLaw{}) or f(HertzLaw{}) as `model` says and returns what it
// returns: code generic in the law (a lambda on `auto law`, then
// decltype(law)) is written once and instantiated for each.
template <class F>
decltype(auto) with_law(ContactModel model, F&& f) {
  switch (model) {
    case ContactModel::kHertz: return f(HertzLaw{});
    case ContactModel::kHooke: break;
  }
  return f(HookeLaw{});
}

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

// The reference kernel: the law for one contact, written for reading. The
// batched kernel below must give the same bits; PairForces also calls this
// one where it visits contacts one by one (for_each_contact_force, for the
// stress). Updates the tangential spring in place (brought into the current tangent
// plane, then advanced by v_t dt, then capped by Coulomb) and returns the
// forces. With advance = false the spring is taken as already current for
// this configuration (forces recomputed without a step in between). With
// p.spring_frame = kProject and f = 1 this is LAMMPS pair
// gran/hooke/history (the default, docs/model.md); kRotate keeps the
// spring's length where LAMMPS drops its normal part.
template <class Law>
inline ContactOutput evaluate_contact(const ContactParams& p, double kt, double dt,
                                      const ContactInput& c, Vec3& spring,
                                      bool advance = true) {
  const Vec3& n = c.n;
  const double vn = dot(c.v_rel, n);
  const Vec3 vt = c.v_rel - vn * n - cross(units::kRadius * c.omega_sum, n);

  // Keep the spring in the tangent plane as the contact rolls: remove the
  // normal part and (kRotate) restore the length, i.e. rotate it with n.
  if (advance) {
    const double s2_old = norm2(spring);
    spring -= dot(spring, n) * n;
    const double s2_new = norm2(spring);
    if (p.spring_frame == SpringFrame::kRotate && s2_new > 0.0) spring *= std::sqrt(s2_old / s2_new);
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

// A batch of touching pairs in structure-of-arrays form, for the pair loop:
// evaluate_contacts() applies the law to all of them in a loop without
// branches, which the compiler vectorises.
struct ContactBatch {
  static constexpr int kCapacity = 128;
  // In: r_ij and its square, v_i - v_j, omega_i + omega_j, m_eff.
  alignas(64) double rx[kCapacity], ry[kCapacity], rz[kCapacity], r2[kCapacity];
  alignas(64) double vx[kCapacity], vy[kCapacity], vz[kCapacity];
  alignas(64) double wx[kCapacity], wy[kCapacity], wz[kCapacity];
  alignas(64) double m_eff[kCapacity];
  // In and out: the tangential spring.
  alignas(64) double sx[kCapacity], sy[kCapacity], sz[kCapacity];
  // Out: force on i, torque on i and on j.
  alignas(64) double fx[kCapacity], fy[kCapacity], fz[kCapacity];
  alignas(64) double tx[kCapacity], ty[kCapacity], tz[kCapacity];
  // Where each contact comes from: particles i < j and list entry k (the
  // pair loop's bookkeeping; the law does not read them).
  std::uint32_t i[kCapacity], j[kCapacity], k[kCapacity];
};

// The batched kernel: evaluate_contact() for contacts [0, m) of a batch,
// operation for operation (so the results are the same to the bit, which
// tests/test_contact_law.cc checks): the two branches of the scalar law
// become selects.
template <class Law, bool kAdvance>
[[gnu::always_inline]] inline void evaluate_contacts(const ContactParams& p, double kt, double dt,
                                                     ContactBatch& b, int m) {
  const double kn = p.kn, gamma_n = p.gamma_n, gamma_t = p.gamma_t, mu = p.mu;
  const bool rotate = p.spring_frame == SpringFrame::kRotate;
  constexpr double kR = units::kRadius;
  for (int c = 0; c < m; ++c) {
    const double r = std::sqrt(b.r2[c]);
    const double inv_r = 1.0 / r;
    const double nx = b.rx[c] * inv_r, ny = b.ry[c] * inv_r, nz = b.rz[c] * inv_r;
    const double overlap = units::kDiameter - r;
    const double vrx = b.vx[c], vry = b.vy[c], vrz = b.vz[c];
    const double vn = vrx * nx + vry * ny + vrz * nz;
    const double ox = kR * b.wx[c], oy = kR * b.wy[c], oz = kR * b.wz[c];
    const double vtx = (vrx - vn * nx) - (oy * nz - oz * ny);
    const double vty = (vry - vn * ny) - (oz * nx - ox * nz);
    const double vtz = (vrz - vn * nz) - (ox * ny - oy * nx);
    double sx = b.sx[c], sy = b.sy[c], sz = b.sz[c];
    if constexpr (kAdvance) {
      const double s2_old = sx * sx + sy * sy + sz * sz;
      const double sn = sx * nx + sy * ny + sz * nz;
      sx -= sn * nx;
      sy -= sn * ny;
      sz -= sn * nz;
      const double s2_new = sx * sx + sy * sy + sz * sz;
      // Computed for every lane, then selected (a zero s2_new gives inf or
      // NaN there, unused): a conditional division would keep the loop scalar.
      const double rescale = std::sqrt(s2_old / s2_new);
      const double scale = rotate & (s2_new > 0.0) ? rescale : 1.0;
      sx *= scale;
      sy *= scale;
      sz *= scale;
      sx += vtx * dt;
      sy += vty * dt;
      sz += vtz * dt;
    }
    const double f = Law::scale(overlap);
    const double m_eff = b.m_eff[c];
    const double fn = f * (kn * overlap - gamma_n * m_eff * vn);
    const double gm = gamma_t * m_eff;
    const double dx = gm * vtx, dy = gm * vty, dz = gm * vtz;
    const double nf = -f;
    double ftx = nf * (kt * sx + dx), fty = nf * (kt * sy + dy), ftz = nf * (kt * sz + dz);
    const double ft_max = mu * std::abs(fn);
    const double ft2 = ftx * ftx + fty * fty + ftz * ftz;
    const bool slip = ft2 > ft_max * ft_max;
    const double ratio = ft_max / std::sqrt(ft2);
    const double cx = ftx * ratio, cy = fty * ratio, cz = ftz * ratio;
    ftx = slip ? cx : ftx;
    fty = slip ? cy : fty;
    ftz = slip ? cz : ftz;
    if constexpr (kAdvance) {
      const bool keep = (kt > 0.0) & (f > 0.0);
      const double back = -1.0 / (f * kt);
      const double bx = back * (ftx + f * dx), by = back * (fty + f * dy), bz = back * (ftz + f * dz);
      sx = slip ? (keep ? bx : 0.0) : sx;
      sy = slip ? (keep ? by : 0.0) : sy;
      sz = slip ? (keep ? bz : 0.0) : sz;
      b.sx[c] = sx;
      b.sy[c] = sy;
      b.sz[c] = sz;
    }
    b.fx[c] = fn * nx + ftx;
    b.fy[c] = fn * ny + fty;
    b.fz[c] = fn * nz + ftz;
    b.tx[c] = -kR * (ny * ftz - nz * fty);
    b.ty[c] = -kR * (nz * ftx - nx * ftz);
    b.tz[c] = -kR * (nx * fty - ny * ftx);
  }
}

}  // namespace chute
