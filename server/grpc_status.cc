#include "server/grpc_status.h"

#include <spdlog/spdlog.h>

#include <exception>
#include <string>

#include "core/validation_error.h"
#include "jobs/spec_error.h"
#include "jobs/sweep_grid.h"
#include "server/service_errors.h"

namespace chute::server {

namespace {

// The longest message a status carries. Messages may quote what a request
// sent (an id, an owner); a request may be as large as an upload
// (--max-upload-mb), and a status echoing megabytes would break the call.
constexpr std::size_t kMaxMessageBytes = 4096;

std::string bounded(std::string text) {
  if (text.size() <= kMaxMessageBytes) return text;
  std::size_t cut = kMaxMessageBytes;
  // Not inside a UTF-8 sequence.
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  const std::size_t dropped = text.size() - cut;
  text.resize(cut);
  return text + "... (" + std::to_string(dropped) + " more bytes)";
}

grpc::Status status_of(std::exception_ptr error);

}  // namespace

grpc::Status to_grpc_status(std::exception_ptr error) {
  const grpc::Status s = status_of(error);
  return {s.error_code(), bounded(s.error_message())};
}

namespace {

grpc::Status status_of(std::exception_ptr error) {
  try {
    std::rethrow_exception(error);
  } catch (const ErrorAt& e) {
    const auto* nested = dynamic_cast<const std::nested_exception*>(&e);
    if (!nested || !nested->nested_ptr()) return {grpc::StatusCode::INTERNAL, e.what()};
    const grpc::Status inner = status_of(nested->nested_ptr());
    return {inner.error_code(), std::string(e.what()) + ": " + inner.error_message()};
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
  } catch (const CallCancelledError& e) {
    return {grpc::StatusCode::CANCELLED, e.what()};
  } catch (const std::exception& e) {
    spdlog::error("internal error: {}", e.what());
    return {grpc::StatusCode::INTERNAL, e.what()};
  } catch (...) {
    return {grpc::StatusCode::INTERNAL, "unknown error"};
  }
}

}  // namespace

}  // namespace chute::server
