// A valid job spec small enough to run in a fraction of a second, the base
// that the spec, CLI and rejection tests edit.
#pragma once

#include "chute/v1/job_spec.pb.h"

namespace chute::test_support {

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

}  // namespace chute::test_support
