// The JSON endpoints of the web view: each is one (or, for a listing, a
// few) calls of chute.v1.ChuteService made on the daemon's own service
// through an in-process channel, with the browser's token as the call's
// `authorization` metadata. So authentication, who may see which job
// (another user's is NOT_FOUND), validation and the error mapping are the
// service's, in one place; this file only turns messages into JSON
// (protobuf's JSON mapping, proto field names) and statuses into HTTP ones.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <grpcpp/channel.h>
#include <grpcpp/client_context.h>

#include "chute/v1/chute_service.grpc.pb.h"

namespace chute::server::http {

struct Answer {
  int status = 200;
  std::string json;
};

// A listing's filters, as the query string gives them (?state=RUNNING&...).
struct JobFilter {
  std::vector<std::string> states;  // Job.State names
  std::string owner;
  std::string sweep_id;
};

class JsonApi {
 public:
  // `jobs_dir`: DATA_DIR/jobs, where a finished job's results.h5 is read
  // for its depth profiles (after GetJob said the caller may see it).
  JsonApi(std::shared_ptr<grpc::Channel> channel, std::filesystem::path jobs_dir);

  // `authorization` is the request's Authorization header ("" when none).
  Answer server_status(const std::string& authorization);
  Answer list_jobs(const std::string& authorization, const JobFilter& filter);  // every page
  Answer list_sweeps(const std::string& authorization);
  Answer job(const std::string& authorization, const std::string& id);
  Answer sweep(const std::string& authorization, const std::string& id);
  // The snapshot and the events that exist now with seq > after_seq:
  // {"snapshot": Job, "events": [JobEvent...]} (WatchJob, read up to the
  // snapshot's last_seq).
  Answer events(const std::string& authorization, const std::string& id, std::int64_t after_seq);
  // A SUCCEEDED job's depth profiles from its results.h5 (FAILED_PRECONDITION
  // before, NOT_FOUND once removed).
  Answer profiles(const std::string& authorization, const std::string& id);

  v1::ChuteService::Stub& stub() { return *stub_; }

 private:
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::ChuteService::Stub> stub_;
  std::filesystem::path jobs_dir_;
};

// A context whose call carries `authorization` (when non-empty) and ends
// after `timeout`.
std::unique_ptr<grpc::ClientContext> call_context(const std::string& authorization,
                                                  std::chrono::milliseconds timeout);

// protobuf's JSON mapping with the proto field names and every field
// (zeros included), so that a script sees the same names as the .proto.
std::string to_json(const google::protobuf::Message& message);

}  // namespace chute::server::http
