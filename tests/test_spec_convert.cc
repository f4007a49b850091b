// The job spec's conversion: defaults, the restitution formula, required
// fields, non-finite numbers, and the filled spec's round trip.
#include "jobs/spec_convert.h"

#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "core/validation_error.h"
#include "jobs/job_spec_json.h"
#include "jobs/spec_error.h"
#include "tests/tiny_spec.h"

namespace {

using chute::RunConfig;
using chute::job::filled_spec;
using chute::job::to_run_config;
using chute::test_support::tiny_spec;
using chute::v1::JobSpec;
using google::protobuf::util::MessageDifferencer;

// Only the required fields.
JobSpec minimal_spec() { return chute::test_support::required_fields_spec(); }

void expect_same_config(const RunConfig& a, const RunConfig& b) {
  EXPECT_EQ(a.geometry.base_length, b.geometry.base_length);
  EXPECT_EQ(a.geometry.base_width, b.geometry.base_width);
  EXPECT_EQ(a.geometry.flowing_particles, b.geometry.flowing_particles);
  EXPECT_EQ(a.geometry.seed, b.geometry.seed);
  EXPECT_EQ(a.contact.model, b.contact.model);
  EXPECT_EQ(a.contact.kn, b.contact.kn);
  EXPECT_EQ(a.contact.gamma_n, b.contact.gamma_n);
  EXPECT_EQ(a.contact.kt_over_kn, b.contact.kt_over_kn);
  EXPECT_EQ(a.contact.gamma_t, b.contact.gamma_t);
  EXPECT_EQ(a.contact.mu, b.contact.mu);
  EXPECT_EQ(a.contact.spring_frame, b.contact.spring_frame);
  EXPECT_EQ(a.angle_deg, b.angle_deg);
  EXPECT_EQ(a.dt, b.dt);
  EXPECT_EQ(a.equilibrate_time, b.equilibrate_time);
  EXPECT_EQ(a.sample_time, b.sample_time);
  EXPECT_EQ(a.skin, b.skin);
  EXPECT_EQ(a.threads, b.threads);
  EXPECT_EQ(a.timeseries_interval, b.timeseries_interval);
  EXPECT_EQ(a.profile_interval, b.profile_interval);
  EXPECT_EQ(a.slab_thickness, b.slab_thickness);
  EXPECT_EQ(a.rheology_stretches, b.rheology_stretches);
  EXPECT_EQ(a.equilibrate_until_steady, b.equilibrate_until_steady);
  EXPECT_EQ(a.steady_window, b.steady_window);
  EXPECT_EQ(a.steady_tolerance, b.steady_tolerance);
  EXPECT_EQ(a.steady_windows, b.steady_windows);
}

TEST(SpecConvert, DefaultsAreTheDocumentedOnes) {
  const RunConfig c = to_run_config(minimal_spec());
  EXPECT_EQ(c.geometry.base_length, 20.0);
  EXPECT_EQ(c.geometry.base_width, 20.0);
  EXPECT_EQ(c.geometry.flowing_particles, 500);
  EXPECT_EQ(c.geometry.seed, 1u);
  EXPECT_EQ(c.contact.model, chute::ContactModel::kHooke);
  EXPECT_DOUBLE_EQ(c.contact.kt_over_kn, 2.0 / 7.0);
  EXPECT_EQ(c.contact.gamma_t, 0.0);
  EXPECT_EQ(c.contact.mu, 0.5);
  EXPECT_EQ(c.contact.spring_frame, chute::SpringFrame::kProject);
  EXPECT_EQ(c.contact.spring_frame, chute::ContactParams{}.spring_frame);
  EXPECT_EQ(c.dt, 0.0);
  EXPECT_EQ(c.equilibrate_time, 0.0);
  EXPECT_EQ(c.sample_time, 2.0);
  EXPECT_EQ(c.threads, 1);
  EXPECT_EQ(c.skin, 0.1);
  const RunConfig defaults;
  EXPECT_EQ(c.timeseries_interval, defaults.timeseries_interval);
  EXPECT_EQ(c.profile_interval, defaults.profile_interval);
  EXPECT_EQ(c.slab_thickness, defaults.slab_thickness);
  EXPECT_EQ(c.rheology_stretches, 4);
  EXPECT_EQ(c.steady_windows, 4);
}

TEST(SpecConvert, FilledSpecWritesEveryDefaultIn) {
  const JobSpec f = filled_spec(minimal_spec());
  EXPECT_TRUE(f.geometry().has_base_length_d());
  EXPECT_EQ(f.geometry().base_width_d(), 20.0);
  EXPECT_TRUE(f.geometry().has_seed());
  EXPECT_EQ(f.contact().model(), JobSpec::Contact::HOOKE);
  EXPECT_DOUBLE_EQ(f.contact().kt_over_kn(), 2.0 / 7.0);
  EXPECT_TRUE(f.contact().has_gamma_t_per_tau());
  EXPECT_EQ(f.contact().friction(), 0.5);
  EXPECT_EQ(f.contact().spring_frame(), JobSpec::Contact::PROJECT);
  EXPECT_TRUE(f.run().has_dt_tau());
  EXPECT_TRUE(f.run().has_equilibrate_tau());
  EXPECT_EQ(f.run().threads(), 1);
  EXPECT_EQ(f.run().skin_d(), 0.1);
  EXPECT_TRUE(f.output().has_timeseries_interval_tau());
  EXPECT_TRUE(f.output().has_profile_interval_tau());
  EXPECT_TRUE(f.output().has_slab_thickness_d());
  EXPECT_EQ(f.output().rheology_stretches(), 4);
  EXPECT_EQ(f.run().steady_windows(), 4);
  EXPECT_FALSE(f.derived().chute_version().empty());
  EXPECT_GT(f.derived().dt_tau(), 0.0);  // the automatic step, not 0
}

TEST(SpecConvert, RestitutionGivesGammaNByTheFormula) {
  // docs/model.md: with a = -ln e_n, gamma_n = 2a sqrt(2kn/m) / sqrt(pi^2 + a^2).
  const double kn = 2e5, e = 0.88, a = -std::log(e);
  const double pi = std::numbers::pi;
  const double expected = 2.0 * a * std::sqrt(2.0 * kn) / std::sqrt(pi * pi + a * a);
  const JobSpec f = filled_spec(minimal_spec());
  EXPECT_NEAR(f.derived().gamma_n_per_tau(), expected, 1e-12 * expected);
  EXPECT_NEAR(f.derived().gamma_n_per_tau(), 51.4, 0.05);         // docs/model.md's value
  EXPECT_NEAR(f.derived().t_col_tau(), 4.97e-3, 0.005e-3);        // docs/model.md's value
  EXPECT_NEAR(f.derived().restitution(), e, 1e-12);
  EXPECT_DOUBLE_EQ(f.derived().kt_mg_per_d(), 2.0 / 7.0 * kn);
  EXPECT_DOUBLE_EQ(f.derived().dt_tau(), std::min(1e-4, f.derived().t_col_tau() / 50.0));
}

TEST(SpecConvert, GammaNCanBeGivenInstead) {
  JobSpec spec = minimal_spec();
  spec.mutable_contact()->set_gamma_n_per_tau(50.0);  // replaces restitution (a oneof)
  const JobSpec f = filled_spec(spec);
  EXPECT_EQ(to_run_config(spec).contact.gamma_n, 50.0);
  EXPECT_FALSE(f.contact().has_restitution());
  EXPECT_NEAR(f.derived().restitution(), 0.883, 0.001);  // docs/model.md: the LAMMPS benchmark's
}

TEST(SpecConvert, RestitutionOneIsAllowed) {
  JobSpec spec = minimal_spec();
  spec.mutable_contact()->set_restitution(1.0);
  EXPECT_EQ(to_run_config(spec).contact.gamma_n, 0.0);
}

TEST(SpecConvert, HertzIsMapped) {
  JobSpec spec = minimal_spec();
  spec.mutable_contact()->set_model(JobSpec::Contact::HERTZ);
  EXPECT_EQ(to_run_config(spec).contact.model, chute::ContactModel::kHertz);
  EXPECT_EQ(filled_spec(spec).contact().model(), JobSpec::Contact::HERTZ);
}

TEST(SpecConvert, SpringFrameIsMapped) {
  JobSpec spec = minimal_spec();
  spec.mutable_contact()->set_spring_frame(JobSpec::Contact::ROTATE);
  EXPECT_EQ(to_run_config(spec).contact.spring_frame, chute::SpringFrame::kRotate);
  EXPECT_EQ(filled_spec(spec).contact().spring_frame(), JobSpec::Contact::ROTATE);
  spec.mutable_contact()->set_spring_frame(JobSpec::Contact::PROJECT);
  EXPECT_EQ(to_run_config(spec).contact.spring_frame, chute::SpringFrame::kProject);
  EXPECT_EQ(filled_spec(spec).contact().spring_frame(), JobSpec::Contact::PROJECT);
}

TEST(SpecConvert, SteadyWindowsAreMapped) {
  JobSpec spec = minimal_spec();
  spec.mutable_run()->set_steady_windows(7);
  EXPECT_EQ(to_run_config(spec).steady_windows, 7);
  EXPECT_EQ(filled_spec(spec).run().steady_windows(), 7);
}

TEST(SpecConvert, MissingRequiredFieldIsNamed) {
  JobSpec spec = minimal_spec();
  spec.mutable_run()->clear_sample_tau();
  try {
    to_run_config(spec);
    FAIL() << "no exception";
  } catch (const chute::job::MissingFieldError& e) {
    EXPECT_EQ(e.field(), "run.sample_tau");
    EXPECT_STREQ(e.what(), "run.sample_tau is required");
  }
}

TEST(SpecConvert, NonFiniteNumbersAreRejectedByField) {
  JobSpec spec = minimal_spec();
  spec.mutable_run()->set_skin_d(std::numeric_limits<double>::quiet_NaN());
  try {
    to_run_config(spec);
    FAIL() << "no exception";
  } catch (const chute::ValidationError& e) {
    EXPECT_EQ(e.field(), "run.skin_d");
    EXPECT_EQ(e.value(), "nan");
  }
  spec = minimal_spec();
  spec.mutable_contact()->set_gamma_n_per_tau(std::numeric_limits<double>::infinity());
  EXPECT_THROW(to_run_config(spec), chute::ValidationError);
}

TEST(SpecConvert, DerivedIsIgnoredOnInput) {
  JobSpec spec = minimal_spec();
  spec.mutable_derived()->set_t_col_tau(123.0);
  spec.mutable_derived()->set_chute_version("0.0.0-bogus");
  const JobSpec f = filled_spec(spec);
  EXPECT_NE(f.derived().t_col_tau(), 123.0);
  EXPECT_NE(f.derived().chute_version(), "0.0.0-bogus");
  expect_same_config(to_run_config(spec), to_run_config(minimal_spec()));
}

TEST(SpecConvert, FilledSpecRoundTripsThroughJson) {
  for (const JobSpec& spec : {minimal_spec(), tiny_spec()}) {
    const JobSpec filled = filled_spec(spec);
    const JobSpec parsed = chute::job::parse_job_spec_json(chute::job::job_spec_to_json(filled));
    EXPECT_TRUE(MessageDifferencer::Equals(parsed, filled)) << chute::job::job_spec_to_json(filled);
    expect_same_config(to_run_config(parsed), to_run_config(spec));
    // Filling is idempotent: spec.json describes exactly what ran.
    EXPECT_TRUE(MessageDifferencer::Equals(filled_spec(parsed), filled));
  }
}

TEST(SpecJson, UnknownFieldIsAnErrorNamingIt) {
  try {
    chute::job::parse_job_spec_json(R"({"run": {"sample_time": 3}})");
    FAIL() << "no exception";
  } catch (const chute::job::SpecParseError& e) {
    EXPECT_NE(std::string(e.what()).find("run.sample_time"), std::string::npos) << e.what();
  }
}

TEST(SpecJson, SyntaxErrorIsOneLine) {
  try {
    chute::job::parse_job_spec_json("{\n  \"name\": \"x\",\n");
    FAIL() << "no exception";
  } catch (const chute::job::SpecParseError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

// The one conversion a front end makes: the filled spec and its config
// together, the config the same as the filled spec's converted again (what
// the daemon's worker does from spec.json).
TEST(SpecConvert, FillJobCarriesTheConfigTheFilledSpecConvertsTo) {
  JobSpec spec = minimal_spec();
  spec.mutable_run()->set_dt_tau(1e-4);
  spec.mutable_output()->set_slab_thickness_d(2.0);
  const chute::job::FilledJob job = chute::job::fill_job(spec);
  EXPECT_EQ(job.spec.SerializeAsString(), filled_spec(spec).SerializeAsString());
  expect_same_config(job.config, to_run_config(job.spec));
  EXPECT_EQ(job.config.slab_thickness, 2.0);
}

}  // namespace
