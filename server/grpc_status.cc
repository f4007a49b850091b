#include "server/grpc_status.h"

#include <spdlog/spdlog.h>

#include "core/validation_error.h"
#include "server/job/spec_error.h"
#include "server/job/sweep_grid.h"
#include "server/service_errors.h"

namespace chute::server {

grpc::Status to_grpc_status(std::exception_ptr error) {
  try {
    std::rethrow_exception(error);
  } catch (const chute::ValidationError& e) {
    // The message already names the field ("spec." marks where it lives in
    // the request).
    return {grpc::StatusCode::INVALID_ARGUMENT, std::string("spec.") + e.what()};
  } catch (const job::MissingFieldError& e) {
    return {grpc::StatusCode::INVALID_ARGUMENT, std::string("spec.") + e.what()};
  } catch (const job::SpecParseError& e) {
    return {grpc::StatusCode::INVALID_ARGUMENT, std::string("spec: ") + e.what()};
  } catch (const job::SweepPointError& e) {
    // Names the point and the field.
    return {grpc::StatusCode::INVALID_ARGUMENT, e.what()};
  } catch (const job::SweepGridError& e) {
    return {grpc::StatusCode::INVALID_ARGUMENT, std::string("sweep: ") + e.what()};
  } catch (const BadRequestError& e) {
    return {grpc::StatusCode::INVALID_ARGUMENT, e.what()};
  } catch (const NotFoundError& e) {
    return {grpc::StatusCode::NOT_FOUND, e.what()};
  } catch (const PreconditionError& e) {
    return {grpc::StatusCode::FAILED_PRECONDITION, e.what()};
  } catch (const QueueFullError& e) {
    return {grpc::StatusCode::RESOURCE_EXHAUSTED, e.what()};
  } catch (const ConflictError& e) {
    return {grpc::StatusCode::ALREADY_EXISTS, e.what()};
  } catch (const LimitError& e) {
    return {grpc::StatusCode::RESOURCE_EXHAUSTED, e.what()};
  } catch (const DrainingError& e) {
    return {grpc::StatusCode::UNAVAILABLE, e.what()};
  } catch (const UnauthenticatedError& e) {
    return {grpc::StatusCode::UNAUTHENTICATED, e.what()};
  } catch (const PermissionError& e) {
    return {grpc::StatusCode::PERMISSION_DENIED, e.what()};
  } catch (const std::exception& e) {
    spdlog::error("internal error: {}", e.what());
    return {grpc::StatusCode::INTERNAL, e.what()};
  } catch (...) {
    return {grpc::StatusCode::INTERNAL, "unknown error"};
  }
}

}  // namespace chute::server
