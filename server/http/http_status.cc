#include "server/http/http_status.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

namespace chute::server::http {

namespace {

struct Row {
  grpc::StatusCode code;
  int http;
  const char* name;
};

constexpr Row kTable[] = {
    {grpc::StatusCode::OK, 200, "OK"},
    {grpc::StatusCode::INVALID_ARGUMENT, 400, "INVALID_ARGUMENT"},
    {grpc::StatusCode::OUT_OF_RANGE, 400, "OUT_OF_RANGE"},
    {grpc::StatusCode::UNAUTHENTICATED, 401, "UNAUTHENTICATED"},
    {grpc::StatusCode::PERMISSION_DENIED, 403, "PERMISSION_DENIED"},
    {grpc::StatusCode::NOT_FOUND, 404, "NOT_FOUND"},
    {grpc::StatusCode::FAILED_PRECONDITION, 409, "FAILED_PRECONDITION"},
    {grpc::StatusCode::ALREADY_EXISTS, 409, "ALREADY_EXISTS"},
    {grpc::StatusCode::RESOURCE_EXHAUSTED, 429, "RESOURCE_EXHAUSTED"},
    {grpc::StatusCode::UNIMPLEMENTED, 501, "UNIMPLEMENTED"},
    {grpc::StatusCode::UNAVAILABLE, 503, "UNAVAILABLE"},
    {grpc::StatusCode::DEADLINE_EXCEEDED, 504, "DEADLINE_EXCEEDED"},
};

const Row* row_for(grpc::StatusCode code) {
  for (const auto& r : kTable)
    if (r.code == code) return &r;
  return nullptr;
}

}  // namespace

int http_status_for(grpc::StatusCode code) {
  const Row* r = row_for(code);
  return r ? r->http : 500;
}

std::string error_json(const grpc::Status& status) {
  const Row* r = row_for(status.error_code());
  // The message as a JSON string, escaped by protobuf's JSON printer.
  google::protobuf::Value message;
  message.set_string_value(status.error_code() == grpc::StatusCode::UNAUTHENTICATED ? "unauthenticated"
                                                                                     : status.error_message());
  std::string text;
  if (!google::protobuf::util::MessageToJsonString(message, &text).ok()) text = "\"\"";
  return std::string("{\"code\":\"") + (r ? r->name : "INTERNAL") + "\",\"error\":" + text + "}";
}

}  // namespace chute::server::http
