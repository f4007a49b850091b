// From the job spec (what a user writes) to the core's RunConfig (what the
// engine runs), and back to a spec with everything written in. This maps
// fields only: the defaults are RunConfig's and the ranges its validate()'s
// (README.md's table is tested against both), so that each is stated once.
// What is checked here is what the core cannot see: a required field left
// out, NaN or infinity, an enum number no value has, and a LAMMPS initial
// state that must agree with the spec.
#pragma once

#include <filesystem>

#include "chute/v1/job_spec.pb.h"
#include "core/chute_run.h"

namespace chute::job {

// Validates the spec and converts it. Fields left out take RunConfig's
// defaults; the `derived` message is ignored. Throws MissingFieldError for a required
// field left out and chute::ValidationError (naming the spec field, the
// value and the allowed range) for a value out of range, NaN or infinity
// included.
chute::RunConfig to_run_config(const chute::v1::JobSpec& spec);

// A spec converted once: the spec with every default written in and
// `derived` filled from the converted config (the record of exactly what
// ran, stored as spec.json), and that config. A front end converts a spec
// once and carries both to the cost and memory estimates and to the run, so
// that the spec is validated and a LAMMPS initial state read once.
// Converting `spec` again gives the same RunConfig.
struct FilledJob {
  chute::v1::JobSpec spec;
  chute::RunConfig config;
};

// Throws as to_run_config.
FilledJob fill_job(const chute::v1::JobSpec& spec);

// The spec with an initial state named relative to a job's directory (an
// upload, kInitialStateFile) named inside `dir`, so that a moved data
// directory still finds it; other specs as they are.
chute::v1::JobSpec initial_state_in(chute::v1::JobSpec spec, const std::filesystem::path& dir);

// fill_job(spec).spec.
chute::v1::JobSpec filled_spec(const chute::v1::JobSpec& spec);

}  // namespace chute::job
