// Extending a finished run (`chute run --extend`, the daemon's ExtendJob):
// the spec it goes on under (its final state is job::kFinalStateFile).
#pragma once

#include <filesystem>
#include <string>

#include "jobs/spec_convert.h"

namespace chute::job {

// The spec `run_spec_json` (a finished run's filled spec, as its final state
// keeps it) with run.sample_tau longer by `more_sample_tau`, filled once:
// the spec that spec.json and the results then hold and its config, with
// an initial state named relative to the job's directory `dir` found there
// (initial_state_in) and kept relative in the spec. `field` names the value
// in errors (the CLI flag, the request field). Throws ValidationError
// naming `field` unless more_sample_tau is finite and > 0, and
// SpecParseError or ValidationError for a spec that does not parse or
// validate.
FilledJob extended_job(const std::string& run_spec_json, double more_sample_tau, const char* field,
                       const std::filesystem::path& dir);

// extended_job's spec as the JSON text of spec.json.
std::string extended_spec_json(const std::string& run_spec_json, double more_sample_tau, const char* field,
                               const std::filesystem::path& dir);

}  // namespace chute::job
