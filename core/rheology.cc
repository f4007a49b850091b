#include "core/rheology.h"

#include <Eigen/Dense>
#include <cmath>

namespace chute {

double shear_rate_from_stress(double kappa, double beta, double sigma) {
  if (sigma <= 0.0) return 0.0;
  // Written so that it does not cancel when beta^2 >> 4 kappa sigma.
  const double disc = std::sqrt(beta * beta + 4.0 * kappa * sigma);
  return beta >= 0.0 ? 2.0 * sigma / (beta + disc) : (disc - beta) / (2.0 * kappa);
}

double omega_at(const RheologyFit& fit, double sigma) {
  const double g = shear_rate_from_stress(fit.kappa, fit.beta, sigma);
  return g > 0.0 ? fit.beta / (fit.kappa * g) : 0.0;
}

namespace {

// Parameters p = (v0, ln kappa, beta): kappa stays positive.
Eigen::VectorXd model(const Eigen::Vector3d& p, const std::vector<double>& z,
                      const std::vector<double>& sigma) {
  const double kappa = std::exp(p[1]), beta = p[2];
  Eigen::VectorXd v(static_cast<Eigen::Index>(z.size()));
  double acc = p[0];
  double g_prev = shear_rate_from_stress(kappa, beta, sigma[0]);
  v[0] = acc;
  for (std::size_t k = 1; k < z.size(); ++k) {
    const double g = shear_rate_from_stress(kappa, beta, sigma[k]);
    acc += 0.5 * (g + g_prev) * (z[k] - z[k - 1]);
    v[static_cast<Eigen::Index>(k)] = acc;
    g_prev = g;
  }
  return v;
}

}  // namespace

RheologyFit fit_rheology(const std::vector<double>& z_all, const std::vector<double>& vx_all,
                         const std::vector<double>& sigma_all, double z_lo, double z_hi) {
  RheologyFit fit;
  std::vector<double> z, sigma;
  std::vector<double> vx;
  for (std::size_t k = 0; k < z_all.size(); ++k)
    if (z_all[k] >= z_lo && z_all[k] <= z_hi && sigma_all[k] > 0.0) {
      z.push_back(z_all[k]);
      vx.push_back(vx_all[k]);
      sigma.push_back(sigma_all[k]);
    }
  fit.points = static_cast<int>(z.size());
  if (fit.points < 4) return fit;
  fit.z_lo = z.front();
  fit.z_hi = z.back();
  const Eigen::Index n = fit.points;
  const Eigen::Map<const Eigen::VectorXd> v_meas(vx.data(), n);

  // Start from Bagnold (beta = 0): v = v0 + kappa^(-1/2) * integral sqrt(sigma),
  // linear in (v0, kappa^(-1/2)).
  Eigen::MatrixXd a(n, 2);
  double s = 0.0;
  a(0, 0) = 1.0;
  a(0, 1) = 0.0;
  for (Eigen::Index k = 1; k < n; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    s += 0.5 * (std::sqrt(sigma[uk]) + std::sqrt(sigma[uk - 1])) * (z[uk] - z[uk - 1]);
    a(k, 0) = 1.0;
    a(k, 1) = s;
  }
  const Eigen::Vector2d lin = a.colPivHouseholderQr().solve(v_meas);
  if (!(lin[1] > 0.0)) return fit;  // velocity must grow with height
  Eigen::Vector3d p(lin[0], std::log(1.0 / (lin[1] * lin[1])), 0.0);

  // Levenberg-Marquardt with a forward-difference Jacobian.
  auto residual = [&](const Eigen::Vector3d& q) { return Eigen::VectorXd(model(q, z, sigma) - v_meas); };
  Eigen::VectorXd r = residual(p);
  double cost = r.squaredNorm();
  double lambda = 1e-3;
  Eigen::MatrixXd jac(n, 3);
  auto jacobian = [&](const Eigen::Vector3d& q, const Eigen::VectorXd& rq) {
    const double kappa = std::exp(q[1]);
    const double g_typ = shear_rate_from_stress(kappa, q[2], sigma[sigma.size() / 2]);
    const Eigen::Vector3d step(1e-7 * (1.0 + std::abs(q[0])), 1e-7, 1e-7 * (std::abs(q[2]) + kappa * g_typ + 1e-12));
    for (int c = 0; c < 3; ++c) {
      Eigen::Vector3d qp = q;
      qp[c] += step[c];
      jac.col(c) = (residual(qp) - rq) / step[c];
    }
  };
  for (int iter = 0; iter < 200; ++iter) {
    jacobian(p, r);
    const Eigen::Matrix3d jtj = jac.transpose() * jac;
    const Eigen::Vector3d jtr = jac.transpose() * r;
    Eigen::Matrix3d damped = jtj;
    damped.diagonal() *= (1.0 + lambda);
    const Eigen::Vector3d delta = damped.ldlt().solve(-jtr);
    const Eigen::Vector3d trial = p + delta;
    const Eigen::VectorXd r_trial = residual(trial);
    const double c_trial = r_trial.squaredNorm();
    if (std::isfinite(c_trial) && c_trial < cost) {
      const bool converged = (cost - c_trial) <= 1e-14 * (cost + 1e-300) || delta.norm() < 1e-12;
      p = trial;
      r = r_trial;
      cost = c_trial;
      lambda = std::max(lambda / 10.0, 1e-12);
      if (converged) break;
    } else {
      lambda *= 10.0;
      if (lambda > 1e12) break;
    }
  }

  jacobian(p, r);
  const int dof = std::max(1, fit.points - 3);
  const double s2 = cost / dof;
  const Eigen::Matrix3d cov = (jac.transpose() * jac).inverse() * s2;
  fit.v0 = p[0];
  fit.kappa = std::exp(p[1]);
  fit.kappa_err = fit.kappa * std::sqrt(std::max(0.0, cov(1, 1)));
  fit.beta = p[2];
  fit.beta_err = std::sqrt(std::max(0.0, cov(2, 2)));
  fit.residual_rms = std::sqrt(cost / fit.points);
  // A kappa that ran off to zero (a purely linear law fits), errors that
  // are not finite, or a kappa not even known to within 100% (a thin or
  // noisy profile, where beta then comes out with either sign) mean the two
  // terms cannot be told apart: no fit. A beta consistent with zero is a
  // fit (Bagnold flow, Omega ~ 0).
  fit.ok = std::isfinite(fit.kappa) && fit.kappa > 1e-12 && std::isfinite(fit.beta) &&
           std::isfinite(fit.kappa_err) && std::isfinite(fit.beta_err) && fit.kappa_err < fit.kappa;
  return fit;
}

}  // namespace chute
