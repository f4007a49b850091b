#include "jobs/extend_spec.h"

#include "core/validation_error.h"
#include "jobs/job_spec_json.h"
#include "jobs/spec_convert.h"

namespace chute::job {

FilledJob extended_job(const std::string& run_spec_json, double more_sample_tau, const char* field,
                       const std::filesystem::path& dir) {
  require_finite(field, more_sample_tau);
  require_positive(field, more_sample_tau);
  v1::JobSpec spec = parse_job_spec_json(run_spec_json);
  spec.mutable_run()->set_sample_tau(spec.run().sample_tau() + more_sample_tau);
  const v1::JobSpec::Geometry as_stored = spec.geometry();
  FilledJob job = fill_job(initial_state_in(std::move(spec), dir));
  if (as_stored.has_initial_state_lammps_data())
    job.spec.mutable_geometry()->set_initial_state_lammps_data(as_stored.initial_state_lammps_data());
  return job;
}

std::string extended_spec_json(const std::string& run_spec_json, double more_sample_tau, const char* field,
                               const std::filesystem::path& dir) {
  return job_spec_to_json(extended_job(run_spec_json, more_sample_tau, field, dir).spec);
}

}  // namespace chute::job
