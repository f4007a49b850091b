// Contact-law parameters and what derives from them (docs/model.md,
// "Collision time, restitution and time step"). Units: stiffness in mg/d, damping
// rates in 1/tau, time in tau = sqrt(d/g).
#pragma once

namespace chute {

enum class ContactModel { kHooke, kHertz };

// How a contact's tangential spring follows its normal as the pair rolls
// (docs/model.md, "Contact law"): projected onto the new tangent plane,
// dropping its normal part (LAMMPS gran/hooke/history; the default), which
// shortens it a little every step the normal turns, or rotated into it
// with its length kept.
enum class SpringFrame { kRotate, kProject };

struct ContactParams {
  ContactModel model = ContactModel::kHooke;
  double kn = 2e5;        // normal stiffness, mg/d
  double gamma_n = 0.0;   // normal damping rate, 1/tau
  double kt_over_kn = 2.0 / 7.0;  // tangential stiffness as a fraction of kn
  double gamma_t = 0.0;   // tangential damping rate, 1/tau
  double mu = 0.5;        // Coulomb friction coefficient
  SpringFrame spring_frame = SpringFrame::kProject;

  double kt() const { return kt_over_kn * kn; }  // tangential stiffness, mg/d

  // gamma_n from a coefficient of restitution e_n in (0, 1] for a binary
  // collision of two flowing spheres (m_eff = m/2).
  // Throws ValidationError on "contact.restitution" outside (0, 1].
  static double gamma_n_for_restitution(double kn, double restitution);

  // Binary collision time t_col = pi (2 kn/m - gamma_n^2/4)^(-1/2) of two
  // flowing spheres under the Hookean law. Hertzian lifetimes are
  // normalised by the same t_col by convention (docs/model.md).
  double collision_time() const;
  // e_n = exp(-gamma_n t_col / 2).
  double restitution() const;
  // Default time step: min(1e-4 tau, t_col / 50).
  double default_dt() const;

  // Throws ValidationError naming the job-spec field ("contact.kn_mg_per_d",
  // ...) if a value is out of range, including an overdamped gamma_n.
  void validate() const;
};

}  // namespace chute
