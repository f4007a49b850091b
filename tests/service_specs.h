// Small specs for the service tests: `quick` finishes in well under a
// second; `settled` builds a pile that samples contacts (so Omega and
// histogram events appear) in a second or two; `slow` runs long enough to
// be cancelled or killed while running.
#pragma once

#include "tests/tiny_spec.h"

namespace chute::test_support {

inline chute::v1::JobSpec quick_spec() {
  auto spec = tiny_spec();
  spec.set_name("quick");
  return spec;
}

inline chute::v1::JobSpec settled_spec() {
  auto spec = tiny_spec();
  spec.set_name("settled");
  spec.mutable_geometry()->set_flowing_particles(300);
  spec.mutable_run()->set_equilibrate_tau(1.0);
  spec.mutable_run()->set_sample_tau(2.0);
  return spec;
}

inline chute::v1::JobSpec slow_spec(double sample_tau = 200.0) {
  auto spec = settled_spec();
  spec.set_name("slow");
  spec.mutable_run()->set_sample_tau(sample_tau);
  return spec;
}

}  // namespace chute::test_support
