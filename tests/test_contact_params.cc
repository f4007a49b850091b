#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/contact_params.h"
#include "core/validation_error.h"

namespace chute {
namespace {

TEST(ContactParams, PaperValuesFromStiffnessAndRestitution) {
  ContactParams p;
  p.kn = 2e5;
  p.gamma_n = ContactParams::gamma_n_for_restitution(p.kn, 0.88);
  // docs/model.md: gamma_n ~ 51.4 / tau, t_col ~ 4.97e-3 tau.
  EXPECT_NEAR(p.gamma_n, 51.4, 0.05);
  EXPECT_NEAR(p.collision_time(), 4.97e-3, 0.005e-3);
  EXPECT_NEAR(p.restitution(), 0.88, 1e-12);
  // t_col / 50 = 9.94e-5 is just under the 1e-4 cap.
  EXPECT_DOUBLE_EQ(p.default_dt(), p.collision_time() / 50.0);
  p.kn = 2e4;
  EXPECT_DOUBLE_EQ(p.default_dt(), 1e-4);
  p.kn = 2e5;
  // Closed form: t_col = sqrt(pi^2 + a^2) / sqrt(2 kn / m), a = -ln e.
  const double a = -std::log(0.88);
  EXPECT_NEAR(p.collision_time(), std::sqrt(std::numbers::pi * std::numbers::pi + a * a) / std::sqrt(4e5),
              1e-15);
}

TEST(ContactParams, BenchmarkDampingGivesItsRestitution) {
  ContactParams p;
  p.kn = 2e5;
  p.gamma_n = 50.0;
  EXPECT_NEAR(p.restitution(), 0.883, 0.0005);
}

TEST(ContactParams, StiffParticlesGetAShorterStep) {
  ContactParams p;
  p.kn = 2e9;
  p.gamma_n = ContactParams::gamma_n_for_restitution(p.kn, 0.88);
  EXPECT_DOUBLE_EQ(p.default_dt(), p.collision_time() / 50.0);
  EXPECT_LT(p.default_dt(), 1e-6);
}

TEST(ContactParams, ValidationNamesTheField) {
  ContactParams p;
  p.kn = -1.0;
  try {
    p.validate();
    FAIL() << "expected ValidationError";
  } catch (const ValidationError& e) {
    EXPECT_EQ(e.field(), "contact.kn_mg_per_d");
    EXPECT_EQ(e.value(), "-1");
    EXPECT_EQ(e.allowed(), "(0, inf)");
  }
  p.kn = 2e5;
  p.mu = -0.1;
  EXPECT_THROW(p.validate(), ValidationError);
  p.mu = 0.5;
  p.gamma_n = 1e4;  // overdamped
  EXPECT_THROW(p.validate(), ValidationError);
  EXPECT_THROW(ContactParams::gamma_n_for_restitution(2e5, 0.0), ValidationError);
  EXPECT_THROW(ContactParams::gamma_n_for_restitution(2e5, 1.5), ValidationError);
  EXPECT_DOUBLE_EQ(ContactParams::gamma_n_for_restitution(2e5, 1.0), 0.0);
}

}  // namespace
}  // namespace chute
