// The one place where exceptions become gRPC status codes.
#pragma once

#include <exception>

#include <grpcpp/support/status.h>

namespace chute::server {

// Converts the exception being handled (call from a catch block, or pass
// std::current_exception()) into a status: spec errors -> INVALID_ARGUMENT
// naming the field, NotFoundError -> NOT_FOUND, PreconditionError ->
// FAILED_PRECONDITION, QueueFullError and LimitError -> RESOURCE_EXHAUSTED,
// DrainingError -> UNAVAILABLE, UnauthenticatedError -> UNAUTHENTICATED,
// PermissionError -> PERMISSION_DENIED, CallCancelledError -> CANCELLED,
// ErrorAt -> as the error it nests, its place in front, anything else ->
// INTERNAL.
grpc::Status to_grpc_status(std::exception_ptr error);

// Runs `body` (returning grpc::Status) and converts what it throws.
template <class Body>
grpc::Status guarded(Body&& body) {
  try {
    return body();
  } catch (...) {
    return to_grpc_status(std::current_exception());
  }
}

}  // namespace chute::server
