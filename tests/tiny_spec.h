// A valid job spec small enough to run in a fraction of a second, the base
// that the spec, CLI and rejection tests edit.
#pragma once

#include "chute/v1/job_spec.pb.h"

namespace chute::test_support {

// Only the fields without a default, for the tests of the defaults.
inline chute::v1::JobSpec required_fields_spec() {
  chute::v1::JobSpec spec;
  spec.mutable_geometry()->set_flowing_particles(500);
  spec.mutable_contact()->set_kn_mg_per_d(2e5);
  spec.mutable_contact()->set_restitution(0.88);
  spec.set_angle_deg(23.0);
  spec.mutable_run()->set_sample_tau(2.0);
  return spec;
}

inline chute::v1::JobSpec tiny_spec() {
  chute::v1::JobSpec spec;
  spec.set_name("tiny");
  spec.mutable_geometry()->set_base_length_d(5.0);
  spec.mutable_geometry()->set_base_width_d(5.0);
  spec.mutable_geometry()->set_flowing_particles(100);
  spec.mutable_contact()->set_model(chute::v1::JobSpec::Contact::HOOKE);
  spec.mutable_contact()->set_kn_mg_per_d(2e5);
  spec.mutable_contact()->set_restitution(0.88);
  spec.set_angle_deg(24.0);
  spec.mutable_run()->set_equilibrate_tau(0.05);
  spec.mutable_run()->set_sample_tau(0.05);
  spec.mutable_run()->set_threads(1);
  return spec;
}

// A spec that passes validation but blows up: an uncapped (friction 1e6),
// very stiff tangential dashpot integrated explicitly is unstable at the
// automatic step, and spheres fly out of the box within the first tau
// once the pile has settled on the base.
inline chute::v1::JobSpec blow_up_spec() {
  auto spec = tiny_spec();
  spec.set_name("blow-up");
  spec.mutable_geometry()->set_flowing_particles(300);
  spec.mutable_contact()->set_friction(1e6);
  spec.mutable_contact()->set_gamma_t_per_tau(1e7);
  spec.mutable_run()->set_equilibrate_tau(1.0);
  spec.mutable_run()->set_sample_tau(1.0);
  return spec;
}

}  // namespace chute::test_support
