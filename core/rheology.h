// The modified Bagnold fit of Brewster et al. (docs/model.md, "Rheology"): fit
// constants kappa, beta of sigma = kappa gdot^2 + beta gdot to a measured
// velocity profile, given the shear stress sigma_xz(z) from the weight of
// the material above. For trial kappa, beta, gdot(z) solves the quadratic
// and v(z) = v(z0) + integral of gdot; least squares over the bulk.
#pragma once

#include <vector>

namespace chute {

struct RheologyFit {
  bool ok = false;
  double kappa = 0.0, kappa_err = 0.0;  // mg/d^2 tau^2 ... in the chute's units
  double beta = 0.0, beta_err = 0.0;
  double v0 = 0.0;          // fitted velocity at the lowest fitted slab
  double residual_rms = 0.0;
  int points = 0;
  double z_lo = 0.0, z_hi = 0.0;  // fitted range
};

// gdot > 0 from sigma = kappa gdot^2 + beta gdot (sigma > 0, kappa > 0).
double shear_rate_from_stress(double kappa, double beta, double sigma);

// Fits the slabs whose centres lie in [z_lo, z_hi]; at least 4 are needed.
// Standard errors from the covariance of the linearised least squares.
RheologyFit fit_rheology(const std::vector<double>& z, const std::vector<double>& vx,
                         const std::vector<double>& sigma_xz, double z_lo, double z_hi);

// Omega = beta / (kappa gdot) with gdot from the fitted law at stress sigma.
double omega_at(const RheologyFit& fit, double sigma);

}  // namespace chute
