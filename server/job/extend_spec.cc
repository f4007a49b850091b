#include "server/job/extend_spec.h"

#include "core/validation_error.h"
#include "server/job/job_spec_json.h"
#include "server/job/spec_convert.h"

namespace chute::job {

std::string extended_spec_json(const std::string& run_spec_json, double more_sample_tau,
                               const char* field) {
  require_finite(field, more_sample_tau);
  require_positive(field, more_sample_tau);
  v1::JobSpec spec = parse_job_spec_json(run_spec_json);
  spec.mutable_run()->set_sample_tau(spec.run().sample_tau() + more_sample_tau);
  spec = filled_spec(spec);
  (void)to_run_config(spec);  // validates
  return job_spec_to_json(spec);
}

}  // namespace chute::job
