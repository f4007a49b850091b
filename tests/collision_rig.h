// Two-body collision experiments shared by the contact tests: set up a pair
// (or a sphere and a frozen one), run until the contact has ended, and report
// what an experimenter would measure.
#pragma once

#include <cmath>
#include <cstdint>

#include "core/box.h"
#include "core/contact_params.h"
#include "core/simulation.h"
#include "core/units.h"

namespace chute::testing {

struct CollisionRecord {
  double duration = 0.0;          // from the interpolated times the distance crosses d
  std::int64_t contact_steps = 0;
  Vec3 v0_before, v0_after;       // sphere 0
  Vec3 v1_before, v1_after;       // sphere 1
  Vec3 omega0_after, omega1_after;
  Vec3 n_at_impact;               // unit normal from 1 to 0 at first contact
  double sum_abs_fn_dt = 0.0;     // integral of |F_n| on sphere 0
  double sum_fn_dt = 0.0;         // integral of F_n on sphere 0
  Vec3 sum_ft_dt;                 // integral of F_t on sphere 0
  Vec3 sum_r_cross_ft_dt;         // integral of (-(d/2) n) x F_t: angular impulse on 0
  double max_ft_over_mu_fn = 0.0; // largest |F_t| / (mu |F_n|) seen
};

// Runs sphere 0 into sphere 1 (frozen if `frozen_partner`) from the given
// states until they have touched and separated. Gravity as given.
inline CollisionRecord collide(const ContactParams& params, double dt, const Vec3& x0,
                               const Vec3& v0, const Vec3& x1, const Vec3& v1,
                               bool frozen_partner, const Vec3& gravity = {},
                               const Vec3& omega0 = {}) {
  Particles p;
  p.add(x0, v0, false);
  p.add(x1, v1, frozen_partner);
  p.omega[0] = omega0;
  Box box{40.0, 40.0};
  SimulationOptions opt;
  opt.dt = dt;
  opt.gravity = gravity;
  Simulation sim(std::move(p), box, params, opt);

  CollisionRecord rec;
  bool touched = false;
  const std::int64_t max_steps = 50'000'000;
  const Particles& q = sim.particles();
  double r_prev = norm(sim.box().delta(q.x[0], q.x[1]));
  double t_start = 0.0;
  // Time at which the distance crosses d between the last two steps.
  auto crossing = [&](double r_a, double r_b) {
    return sim.time() - dt + dt * (r_a - units::kDiameter) / (r_a - r_b);
  };
  for (std::int64_t s = 0; s < max_steps; ++s) {
    const Vec3 va = q.v[0], vb = q.v[1];
    sim.step();
    const Vec3 rij = sim.box().delta(q.x[0], q.x[1]);
    const double r = norm(rij);
    const bool touching = r < units::kDiameter;
    if (touching && !touched) {
      touched = true;
      t_start = crossing(r_prev, r);
      rec.v0_before = va;
      rec.v1_before = vb;
      rec.n_at_impact = rij * (1.0 / r);
    }
    if (touching) {
      ++rec.contact_steps;
      const Vec3 n = rij * (1.0 / r);
      // Contact force on sphere 0 (minus its weight).
      const Vec3 f = q.force[0] - units::kMass * gravity;
      const double fn = dot(f, n);
      const Vec3 ft = f - fn * n;
      rec.sum_fn_dt += fn * dt;
      rec.sum_abs_fn_dt += std::abs(fn) * dt;
      rec.sum_ft_dt += ft * dt;
      rec.sum_r_cross_ft_dt += cross(-units::kRadius * n, ft) * dt;
      if (params.mu > 0.0 && std::abs(fn) > 0.0)
        rec.max_ft_over_mu_fn = std::max(rec.max_ft_over_mu_fn, norm(ft) / (params.mu * std::abs(fn)));
    }
    if (touched && !touching) {
      rec.duration = crossing(r_prev, r) - t_start;
      break;
    }
    r_prev = r;
  }
  rec.v0_after = sim.particles().v[0];
  rec.v1_after = sim.particles().v[1];
  rec.omega0_after = sim.particles().omega[0];
  rec.omega1_after = sim.particles().omega[1];
  return rec;
}

}  // namespace chute::testing
