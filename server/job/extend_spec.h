// Extending a finished run (`chute run --extend`, the daemon's ExtendJob):
// where a run keeps its exact final state, and the spec it goes on under.
#pragma once

#include <string>

namespace chute::job {

// The finished run's exact final state, next to its results: a checkpoint
// (the particles, the open contacts with their springs and the statistics
// so far) from which extend_chute() goes on. The size of a checkpoint: 136
// bytes per sphere, 56 per open contact, and the lifetime histograms of
// every slab (406 kB for examples/small_chute.json's 1000 spheres).
inline constexpr const char* kFinalStateFileName = "final_state.h5";

// The spec `run_spec_json` (a finished run's filled spec, as its final state
// keeps it) with run.sample_tau longer by `more_sample_tau`, filled, as the
// JSON text that spec.json and the results then hold. `field` names the
// value in errors (the CLI flag, the request field). Throws ValidationError
// naming `field` unless more_sample_tau is finite and > 0, and SpecParseError
// or ValidationError for a spec that does not parse or validate.
std::string extended_spec_json(const std::string& run_spec_json, double more_sample_tau,
                               const char* field);

}  // namespace chute::job
