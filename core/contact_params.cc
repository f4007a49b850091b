#include "core/contact_params.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/units.h"
#include "core/validation_error.h"

namespace chute {

namespace {
constexpr double kPi = std::numbers::pi;
// Two flowing spheres: m_eff = m/2, so the undamped angular frequency is
// sqrt(kn / m_eff) = sqrt(2 kn / m).
double pair_omega0_sq(double kn) { return 2.0 * kn / units::kMass; }
}  // namespace

double ContactParams::gamma_n_for_restitution(double kn, double restitution) {
  require_in_range("contact.restitution", restitution, 0.0, true, 1.0, false);
  const double a = -std::log(restitution);
  return 2.0 * a * std::sqrt(pair_omega0_sq(kn)) / std::sqrt(kPi * kPi + a * a);
}

double ContactParams::collision_time() const {
  return kPi / std::sqrt(pair_omega0_sq(kn) - 0.25 * gamma_n * gamma_n);
}

double ContactParams::restitution() const { return std::exp(-0.5 * gamma_n * collision_time()); }

double ContactParams::default_dt() const { return std::min(1e-4, collision_time() / 50.0); }

void ContactParams::validate() const {
  require_positive("contact.kn_mg_per_d", kn);
  require_non_negative("contact.gamma_n_per_tau", gamma_n);
  // Beyond critical damping there is no collision time and no bounce.
  const double critical = 2.0 * std::sqrt(pair_omega0_sq(kn));
  if (!(gamma_n < critical))
    throw ValidationError("contact.gamma_n_per_tau", format_number(gamma_n),
                          "[0, " + format_number(critical) + ") (underdamped for this kn)");
  require_non_negative("contact.kt_over_kn", kt_over_kn);
  require_non_negative("contact.gamma_t_per_tau", gamma_t);
  require_non_negative("contact.friction", mu);
}

}  // namespace chute
