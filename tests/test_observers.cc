// The online observables against exact results: sphere-slab volumes,
// histogram normalisation, the rheology fit on synthetic Bagnold and
// modified-Bagnold profiles, steady-state windows, contact lifetimes of a
// dilute gas (binary collisions last t_col) and the momentum balance of a
// chute (measured stress = weight of the material above).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/chute_run.h"
#include "core/histogram.h"
#include "core/lifetime_observer.h"
#include "core/profiles.h"
#include "core/rheology.h"
#include "core/rng.h"
#include "core/sampling_drift.h"
#include "core/simulation.h"
#include "core/steady_state.h"
#include "core/units.h"

namespace chute {
namespace {

TEST(SphereSlabVolume, SlicesAddUpToTheSphere) {
  const double full = std::numbers::pi / 6.0;
  for (double zc : {0.0, 0.3, 0.77}) {
    double sum = 0.0;
    for (double lo = -2.0; lo < 2.0; lo += 0.3) sum += sphere_slab_volume(zc, 0.5, lo, lo + 0.3);
    EXPECT_NEAR(sum, full, 1e-14);
  }
  EXPECT_NEAR(sphere_slab_volume(0.0, 0.5, 0.0, 1.0), 0.5 * full, 1e-15);
  EXPECT_EQ(sphere_slab_volume(0.0, 0.5, 0.6, 1.0), 0.0);
}

TEST(Histogram, DensityIntegratesToTheFractionInRange) {
  Histogram h = Histogram::linear(0.0, 10.0, 100);
  Histogram l = Histogram::logarithmic(1e-2, 1e4, 10);
  Rng rng(1);
  for (int k = 0; k < 100'000; ++k) {
    const double x = -std::log(1.0 - rng.uniform()) * 2.0;  // exponential, mean 2
    h.add(x);
    l.add(x);
  }
  double integral = 0.0;
  const auto d = h.density();
  for (std::size_t k = 0; k < d.size(); ++k) integral += d[k] * (h.edges()[k + 1] - h.edges()[k]);
  EXPECT_NEAR(integral, 1.0 - h.overflow() / h.total(), 1e-12);
  EXPECT_NEAR(h.overflow() / h.total(), std::exp(-5.0), 0.002);
  // P = exp(-x/2)/2 falls below 1e-3 at x = 2 ln 500 = 12.4: beyond the
  // linear range, so only the log bins see it.
  EXPECT_NEAR(l.last_edge_above(1e-3), 12.4, 2.0);
  EXPECT_NEAR(h.density()[0], 0.5, 0.02);
}

// A synthetic profile from the law itself: sigma = c (h - z), v from the
// exact integral of gdot.
struct Synthetic {
  std::vector<double> z, v, sigma;
};
Synthetic synthetic(double kappa, double beta, double h) {
  Synthetic s;
  const double c = 0.5;
  double v = 0.3;
  for (int k = 0; k < 20; ++k) {
    const double z = 0.5 + k;
    s.z.push_back(z);
    s.sigma.push_back(c * (h - z));
    if (k > 0) {
      // Fine Simpson integration of gdot over the slab.
      const int m = 200;
      double acc = 0.0;
      for (int q = 0; q <= m; ++q) {
        const double zz = z - 1.0 + static_cast<double>(q) / m;
        const double w = (q == 0 || q == m) ? 1.0 : (q % 2 ? 4.0 : 2.0);
        acc += w * shear_rate_from_stress(kappa, beta, c * (h - zz));
      }
      v += acc / (3.0 * m);
    }
    s.v.push_back(v);
  }
  return s;
}

TEST(RheologyFit, RecoversKappaAndBetaOfAModifiedBagnoldProfile) {
  const Synthetic s = synthetic(40.0, 3.0, 24.0);
  const RheologyFit fit = fit_rheology(s.z, s.v, s.sigma, 2.0, 18.0);
  ASSERT_TRUE(fit.ok);
  // The fit integrates by the trapezoid rule over unit slabs: a model
  // error of ~1e-3 relative, far below the statistical error of real data.
  EXPECT_NEAR(fit.kappa, 40.0, 0.02 * 40.0);
  EXPECT_NEAR(fit.beta, 3.0, 0.05 * 3.0);
  EXPECT_GT(fit.kappa_err, 0.0);
  const double omega = omega_at(fit, 0.5 * 12.0);
  EXPECT_NEAR(omega, 3.0 / (40.0 * shear_rate_from_stress(40.0, 3.0, 6.0)), 0.05 * omega);
}

TEST(RheologyFit, IsRefusedWhenNoiseHidesKappa) {
  // The same modified-Bagnold profile with a fixed zig-zag of growing
  // amplitude on v: small noise still fits, large noise leaves kappa
  // undetermined (error above the value) and the fit is refused.
  bool refused = false;
  for (const double noise : {1e-4, 1e-3, 1e-2, 3e-2, 0.1, 0.3}) {
    Synthetic s = synthetic(40.0, 3.0, 24.0);
    for (std::size_t k = 0; k < s.v.size(); ++k) s.v[k] += (k % 2 ? noise : -noise) * (1.0 + 0.3 * static_cast<double>(k % 3));
    const RheologyFit fit = fit_rheology(s.z, s.v, s.sigma, 2.0, 18.0);
    std::printf("noise %.0e: ok %d, kappa %.4g +- %.2g, beta %.4g +- %.2g\n", noise, fit.ok, fit.kappa,
                fit.kappa_err, fit.beta, fit.beta_err);
    if (noise <= 1e-3) {
      EXPECT_TRUE(fit.ok) << noise;
    }
    if (fit.ok) {
      EXPECT_LT(fit.kappa_err, fit.kappa) << noise;
    }
    refused |= !fit.ok;
  }
  EXPECT_TRUE(refused) << "the largest noise must leave kappa undetermined";
}

TEST(RheologyFit, BagnoldProfileGivesOmegaNearZero) {
  const Synthetic s = synthetic(40.0, 0.0, 24.0);
  const RheologyFit fit = fit_rheology(s.z, s.v, s.sigma, 2.0, 18.0);
  ASSERT_TRUE(fit.ok);
  EXPECT_NEAR(fit.kappa, 40.0, 0.02 * 40.0);
  EXPECT_LT(std::abs(omega_at(fit, 6.0)), 0.01);
}

TEST(SteadyState, ConstantEnergyIsSteadyARampIsNot) {
  SteadyStateDetector flat(10, 0.01), ramp(10, 0.01);
  for (int k = 0; k < 100; ++k) {
    flat.add(0.1 * k, 1.0 + 0.001 * std::sin(k));
    ramp.add(0.1 * k, 1.0 + 0.05 * k);
  }
  EXPECT_TRUE(flat.steady());
  // Three passing comparisons: windows 1-2, 2-3, 3-4; steady at the end of the fourth.
  EXPECT_NEAR(flat.steady_time(), 3.9, 1e-12);
  EXPECT_FALSE(ramp.steady());
  EXPECT_GT(ramp.last_change(), 0.01);
  // One window pair that passes by chance amid change is not steady.
  SteadyStateDetector lucky(1, 0.01);
  for (double ke : {1.0, 1.5, 1.505, 2.0, 2.5}) lucky.add(0.0, ke);
  EXPECT_FALSE(lucky.steady());
}

TEST(SteadyState, ACreepThatEveryPairPassesAddsUpOverTheWindows) {
  // +0.6% per window: each window within 1% of the one before, the fourth
  // 1.8% above the first. Two windows call it steady at once.
  SteadyStateDetector four(1, 0.01), two(1, 0.01, 2);
  for (int k = 0; k < 20; ++k) {
    four.add(k, std::pow(1.006, k));
    two.add(k, std::pow(1.006, k));
  }
  EXPECT_FALSE(four.steady());
  EXPECT_TRUE(two.steady());
  EXPECT_EQ(two.steady_time(), 1.0);
  // Half that creep spans 0.9% over four windows: steady at the fourth.
  SteadyStateDetector slow(1, 0.01);
  for (int k = 0; k < 20; ++k) slow.add(k, std::pow(1.003, k));
  EXPECT_TRUE(slow.steady());
  EXPECT_EQ(slow.steady_time(), 3.0);
}

TEST(SteadyState, ARelaxingFlowPassesWithinTheBoundOfItsSpan) {
  // KE(t) = 1 - 0.5 exp(-t / T), T = 300 tau, windows of 25 tau, 2%: the
  // test accepts a flow about tolerance x T / (window x (windows - 1)) =
  // 8% from steady (each pair alone: 24%, as the 37 d chutes showed).
  const double T = 300.0, dt = 0.5;
  for (int windows : {2, 4, 8}) {
    SteadyStateDetector d(50, 0.02, windows);
    double t = 0.0;
    while (!d.steady() && t < 1e4) {
      t += dt;
      d.add(t, 1.0 - 0.5 * std::exp(-t / T));
    }
    ASSERT_TRUE(d.steady()) << windows;
    const double gap = 0.5 * std::exp(-d.steady_time() / T);  // of the steady KE, 1
    const double bound = 0.02 * T / (25.0 * (windows - 1));
    EXPECT_LT(gap, bound) << windows;
    // The bound is a linearisation: exp(span / T) - 1 > span / T, and the
    // span closes at a window boundary. It is right to within a third.
    EXPECT_GT(gap, 0.65 * bound) << windows;
  }
}

TEST(SamplingDrift, ALineGivesItsChangeOverTheSamplingNoiseAloneLittle) {
  // Before t = 5 the series does anything; from 5 to 10 it is 2 + 0.1 t:
  // it changes by 0.5 about a mean of 2.75.
  std::vector<double> t, ramp, noisy;
  for (int k = 0; k <= 100; ++k) {
    t.push_back(0.1 * k);
    ramp.push_back(t.back() < 5.0 ? 100.0 * k : 2.0 + 0.1 * t.back());
    noisy.push_back(1.0 + 0.01 * std::sin(7.0 * k));
  }
  EXPECT_NEAR(relative_drift(t, ramp, 4.95), 0.5 / 2.75, 1e-12);
  // Fluctuations of 1% without a trend: a change well under them.
  EXPECT_LT(std::abs(relative_drift(t, noisy, 4.95)), 0.005);
  const SamplingDrift d = sampling_drift(t, ramp, noisy, 4.95);
  EXPECT_EQ(d.samples, 51);
  EXPECT_EQ(d.ke_change, relative_drift(t, ramp, 4.95));
  EXPECT_EQ(d.vx_mean_change, relative_drift(t, noisy, 4.95));
  // Undefined: fewer than three samples, or a series about zero.
  EXPECT_TRUE(std::isnan(relative_drift(t, ramp, 9.85)));
  EXPECT_TRUE(std::isnan(relative_drift(t, std::vector<double>(t.size(), 0.0), 0.0)));
  EXPECT_TRUE(std::isnan(relative_drift({}, {}, 0.0)));
}

TEST(ContactLifetimes, DiluteGasCollisionsLastOneCollisionTime) {
  // 2000 spheres at volume fraction 0.13: nearly all contacts are binary
  // collisions, which under the Hookean law last exactly t_col.
  Particles p;
  Rng rng(5);
  const Box box{20.0, 20.0};
  while (p.size() < 2000) {
    const Vec3 x{rng.uniform(0, 20), rng.uniform(0, 20), rng.uniform(0, 20)};
    bool free = true;
    for (std::size_t i = 0; i < p.size() && free; ++i) free = norm2(box.delta(x, p.x[i])) >= 1.0;
    if (free) p.add(x, {rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)}, false);
  }
  ContactParams c;
  c.gamma_n = ContactParams::gamma_n_for_restitution(c.kn, 0.88);
  SimulationOptions opt;
  opt.dt = c.default_dt();
  Simulation sim(std::move(p), box, c, opt);
  LifetimeObserver obs(c.collision_time(), opt.dt, 1.0);
  obs.start(1);
  sim.set_record_contact_events(true);
  for (int k = 0; k < 20'000; ++k) {
    sim.step();
    obs.record(sim.ended_contacts());
  }
  const LifetimeObserver::Slab all = obs.combined(-1e9, 1e9);
  const LifetimeSummary s = LifetimeObserver::summarize(all, 1e-3);
  std::printf("dilute gas: %lld collisions, <tau_c*> = %.4f, max %.3f\n",
              static_cast<long long>(s.count), s.mean_tau_star, s.max_tau_star);
  EXPECT_GT(s.count, 1000);
  EXPECT_NEAR(s.mean_tau_star, 1.0, 0.02);
  const auto d = all.linear.density();
  const std::size_t peak = static_cast<std::size_t>(std::max_element(d.begin(), d.end()) - d.begin());
  const double width = all.linear.edges()[1] - all.linear.edges()[0];
  EXPECT_NEAR(0.5 * (all.linear.edges()[peak] + all.linear.edges()[peak + 1]), 1.0, width);
}

TEST(MomentumBalance, MeasuredStressCarriesTheWeightAboveInASteadyChute) {
  RunConfig cfg;
  cfg.geometry.base_length = 8.0;
  cfg.geometry.base_width = 8.0;
  cfg.geometry.flowing_particles = 700;
  cfg.contact.gamma_n = ContactParams::gamma_n_for_restitution(cfg.contact.kn, 0.88);
  // At 22 degrees this 10 d deep pile flows at a steady mean speed (about
  // 0.55 sqrt(gd) after 5 tau); at 24 it accelerates and the downslope
  // balance is off by the acceleration. That state was found with the
  // spring rotated (the default until docs/model.md chose PROJECT); with it
  // projected the top bulk slab is still 7% off the weight above at 16 tau.
  cfg.contact.spring_frame = SpringFrame::kRotate;
  cfg.angle_deg = 22.0;
  cfg.equilibrate_time = 8.0;
  cfg.sample_time = 8.0;
  std::atomic<bool> stop{false};
  Progress last;
  const RunResults r = run_chute(cfg, [&](const Progress& pr) { last = pr; }, stop);
  const DepthProfiles& p = r.profiles;
  const double h = r.rheology.h;
  ASSERT_GT(h, 5.0);
  // The live statistics of the last report (after the last step) are the
  // final ones: the same histogram and fit, errors included.
  EXPECT_EQ(last.phase, Phase::kDone);
  EXPECT_EQ(last.log_edges, r.contacts.log_edges);
  EXPECT_EQ(last.log_density, r.contacts.log_density);
  EXPECT_EQ(last.lifetimes, r.contacts.bulk.count);
  EXPECT_EQ(last.fit_ok, r.rheology.fit.ok);
  if (r.rheology.fit.ok) {
    EXPECT_EQ(last.kappa, r.rheology.fit.kappa);
    EXPECT_EQ(last.kappa_err, r.rheology.fit.kappa_err);
    EXPECT_EQ(last.beta_err, r.rheology.fit.beta_err);
    EXPECT_GT(last.kappa_err, 0.0);
  }
  int checked = 0;
  for (std::size_t k = 0; k < p.z.size(); ++k) {
    if (p.z[k] < 0.2 * h || p.z[k] > 0.8 * h) continue;
    const double zz = p.stress_measured[9 * k + 8];
    // Compressive-positive stress: the plane's shear traction is s_zx < 0
    // for a downslope (+x) weight.
    const double zx = -p.stress_measured[9 * k + 6];
    std::printf("z %.1f: s_zz %.4f vs weight %.4f, -s_zx %.4f vs %.4f\n", p.z[k], zz, p.sigma_zz[k], zx,
                p.sigma_xz[k]);
    EXPECT_NEAR(zz, p.sigma_zz[k], 0.05 * p.sigma_zz[k]) << "z = " << p.z[k];
    EXPECT_NEAR(zx, p.sigma_xz[k], 0.05 * p.sigma_xz[k]) << "z = " << p.z[k];
    ++checked;
  }
  EXPECT_GE(checked, 3);
  // The lifetimes of the same run: peaked at 1, mean above it.
  EXPECT_GT(r.contacts.bulk.count, 1000);
  EXPECT_GT(r.contacts.bulk.mean_tau_star, 1.0);
  EXPECT_GT(r.contacts.n_c, 0.0);
}

}  // namespace
}  // namespace chute
