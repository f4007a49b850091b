// From the job spec (what a user writes) to the core's RunConfig (what the
// engine runs), and back to a spec with everything written in.
#pragma once

#include "chute/v1/job_spec.pb.h"
#include "core/chute_run.h"

namespace chute::job {

// Validates the spec and converts it. Fields left out take the defaults
// documented in job_spec.proto (which are RunConfig's defaults); the
// `derived` message is ignored. Throws MissingFieldError for a required
// field left out and chute::ValidationError (naming the spec field, the
// value and the allowed range) for a value out of range, NaN or infinity
// included.
chute::RunConfig to_run_config(const chute::v1::JobSpec& spec);

// The spec with every default written in and `derived` filled from the
// converted config: the record of exactly what ran, stored as spec.json.
// Converting it again gives the same RunConfig. Throws as to_run_config.
chute::v1::JobSpec filled_spec(const chute::v1::JobSpec& spec);

}  // namespace chute::job
