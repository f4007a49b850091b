// Errors of the daemon's own making (as opposed to a bad spec, which the
// spec code reports with chute::ValidationError and the errors of
// jobs/spec_error.h). to_grpc_status (grpc_status.h) maps each to its
// gRPC code in one place.
#pragma once

#include <stdexcept>

namespace chute::server {

// No job has that id.                                         -> NOT_FOUND
class NotFoundError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};
// The job is not in a state that allows the call.             -> FAILED_PRECONDITION
class PreconditionError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};
// A request field other than the spec is unusable.            -> INVALID_ARGUMENT
class BadRequestError : public std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};
// The queue (or the owner's share of it) is full.              -> RESOURCE_EXHAUSTED
class QueueFullError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};
// A request_id already names a job with another spec or owner.  -> ALREADY_EXISTS
class ConflictError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};
// A job beyond an admin limit: spec size, job cost, free disk.  -> RESOURCE_EXHAUSTED
class LimitError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};
// The daemon is shutting down.                                 -> UNAVAILABLE
class DrainingError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};
// No token, or one the token file does not hold.              -> UNAUTHENTICATED
class UnauthenticatedError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};
// The caller may not act on this job (someone else's).        -> PERMISSION_DENIED
class PermissionError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};
// The client cancelled the call (a watcher went away).          -> CANCELLED
class CallCancelledError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};
// Where, in a request of many parts, the error it nests happened ("jobs[3]",
// a sweep's point): thrown with std::throw_with_nested, mapped as the
// nested error with `where: ` in front of its message.
class ErrorAt : public std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace chute::server
