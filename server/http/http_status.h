// The one table from a gRPC status to what the web view answers: the JSON
// endpoints call the daemon's own service, so its codes (and its one error
// mapping, server/grpc_status.cc) decide every answer.
#pragma once

#include <string>

#include <grpcpp/support/status.h>

namespace chute::server::http {

// UNAUTHENTICATED -> 401, PERMISSION_DENIED -> 403, NOT_FOUND -> 404,
// INVALID_ARGUMENT and OUT_OF_RANGE -> 400, FAILED_PRECONDITION and
// ALREADY_EXISTS -> 409, RESOURCE_EXHAUSTED -> 429, UNIMPLEMENTED -> 501,
// UNAVAILABLE -> 503, DEADLINE_EXCEEDED -> 504, OK -> 200, others -> 500.
int http_status_for(grpc::StatusCode code);

// {"error": message, "code": "NOT_FOUND"}. A refused token says nothing
// more than that (no detail a prober could use).
std::string error_json(const grpc::Status& status);

}  // namespace chute::server::http
