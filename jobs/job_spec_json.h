// The job spec's JSON form: protobuf's JSON mapping with the field names of
// job_spec.proto.
#pragma once

#include <string>
#include <string_view>

#include "chute/v1/job_spec.pb.h"

namespace chute::job {

// Parses JSON text into a JobSpec. Unknown fields are an error, so that a
// misspelt field is not silently replaced by its default. Throws
// SpecParseError with a one-line message naming the field where there is one.
chute::v1::JobSpec parse_job_spec_json(std::string_view json);

// Pretty-printed JSON with every field written, defaults included, under
// the names of the .proto file. parse_job_spec_json reads it back exactly.
std::string job_spec_to_json(const chute::v1::JobSpec& spec);

}  // namespace chute::job
