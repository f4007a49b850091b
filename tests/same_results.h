// Two runs' results compared bit for bit (NaN included), field by field:
// results.h5 itself differs between equal runs by its wall_seconds. What
// the tests of extended runs (`chute run --extend`, a fetched job extended
// locally) hold equal.
#pragma once

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "core/run_results.h"

namespace chute::test_support {

// Bit for bit, NaN included.
inline bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
inline bool same(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

#define CHUTE_EXPECT_SAME(field) EXPECT_TRUE(same(a.field, b.field)) << #field

inline void expect_same_results(const chute::RunResults& a, const chute::RunResults& b) {
  EXPECT_EQ(a.steps_equilibrate, b.steps_equilibrate);
  EXPECT_EQ(a.steps_sample, b.steps_sample);
  EXPECT_EQ(a.interrupted, b.interrupted);
  EXPECT_EQ(a.steady_reached, b.steady_reached);
  CHUTE_EXPECT_SAME(steady_time);
  CHUTE_EXPECT_SAME(drift.ke_change);
  CHUTE_EXPECT_SAME(drift.vx_mean_change);
  EXPECT_EQ(a.drift.samples, b.drift.samples);
  CHUTE_EXPECT_SAME(timeseries.t);
  CHUTE_EXPECT_SAME(timeseries.ke_per_particle);
  CHUTE_EXPECT_SAME(timeseries.vx_mean);
  CHUTE_EXPECT_SAME(timeseries.n_c);
  EXPECT_EQ(a.profiles.samples, b.profiles.samples);
  CHUTE_EXPECT_SAME(profiles.z);
  CHUTE_EXPECT_SAME(profiles.phi);
  CHUTE_EXPECT_SAME(profiles.vx);
  CHUTE_EXPECT_SAME(profiles.shear_rate);
  CHUTE_EXPECT_SAME(profiles.granular_temperature);
  CHUTE_EXPECT_SAME(profiles.n_c);
  CHUTE_EXPECT_SAME(profiles.tau_c_mean_star);
  CHUTE_EXPECT_SAME(profiles.sigma_xz);
  CHUTE_EXPECT_SAME(profiles.stress_measured);
  CHUTE_EXPECT_SAME(profiles.omega);
  CHUTE_EXPECT_SAME(contacts.linear_density);
  CHUTE_EXPECT_SAME(contacts.log_density);
  CHUTE_EXPECT_SAME(contacts.slab_linear_density);
  CHUTE_EXPECT_SAME(contacts.slab_count);
  CHUTE_EXPECT_SAME(contacts.slab_mean_tau_star);
  EXPECT_EQ(a.contacts.bulk.count, b.contacts.bulk.count);
  CHUTE_EXPECT_SAME(contacts.bulk.mean_tau_star);
  CHUTE_EXPECT_SAME(contacts.bulk.max_tau_star);
  CHUTE_EXPECT_SAME(contacts.bulk.tau_l_star);
  EXPECT_EQ(a.contacts.censored, b.contacts.censored);
  EXPECT_EQ(a.contacts.base_count, b.contacts.base_count);
  CHUTE_EXPECT_SAME(contacts.base_mean_tau_star);
  CHUTE_EXPECT_SAME(contacts.n_c);
  EXPECT_EQ(a.rheology.fit.ok, b.rheology.fit.ok);
  CHUTE_EXPECT_SAME(rheology.fit.kappa);
  CHUTE_EXPECT_SAME(rheology.fit.beta);
  CHUTE_EXPECT_SAME(rheology.fit.kappa_err);
  CHUTE_EXPECT_SAME(rheology.h);
  CHUTE_EXPECT_SAME(rheology.omega_mid);
  CHUTE_EXPECT_SAME(rheology.gdot_tau_l_mid);
}

#undef CHUTE_EXPECT_SAME

}  // namespace chute::test_support
