#include "server/http/json_api.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <charconv>
#include <stdexcept>

#include "core/results_file.h"
#include "server/http/http_status.h"
#include "jobs/job_dir.h"

namespace chute::server::http {

namespace {

// A listing is a few pages; a call that takes longer than this is stuck.
constexpr std::chrono::seconds kCallTimeout{20};
// ListJobs pages read for one listing (1000 jobs each).
constexpr int kMaxPages = 20;

Answer failure(const grpc::Status& status) { return {http_status_for(status.error_code()), error_json(status)}; }

template <class Message>
Answer answer(const grpc::Status& status, const Message& message) {
  if (!status.ok()) return failure(status);
  return {200, to_json(message)};
}

// A JSON number; NaN and infinities (an empty slab's ratio, an error
// without two stretches) have no JSON form and are null.
void append_number(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  // The shortest text that reads back as the same double.
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, ec == std::errc{} ? end : buf);
}

void append_array(std::string& out, const char* name, const std::vector<double>& values) {
  out += '"';
  out += name;
  out += "\":[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) out += ',';
    append_number(out, values[i]);
  }
  out += "],";
}

void append_field(std::string& out, const char* name, double value) {
  out += '"';
  out += name;
  out += "\":";
  append_number(out, value);
}

// One unary call of the service with the browser's token, as an Answer.
template <class Request, class Response>
Answer unary(v1::ChuteService::Stub& stub,
             grpc::Status (v1::ChuteService::Stub::*method)(grpc::ClientContext*, const Request&, Response*),
             const std::string& authorization, const Request& request) {
  Response response;
  auto ctx = call_context(authorization, kCallTimeout);
  const auto status = (stub.*method)(ctx.get(), request, &response);
  return answer(status, response);
}

}  // namespace

std::unique_ptr<grpc::ClientContext> call_context(const std::string& authorization,
                                                  std::chrono::milliseconds timeout) {
  auto ctx = std::make_unique<grpc::ClientContext>();
  if (!authorization.empty()) ctx->AddMetadata("authorization", authorization);
  ctx->set_deadline(std::chrono::system_clock::now() + timeout);
  return ctx;
}

std::string to_json(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string out;
  const auto status = google::protobuf::util::MessageToJsonString(message, &out, options);
  if (!status.ok()) throw std::runtime_error("JSON of " + message.GetTypeName() + ": " + std::string(status.message()));
  return out;
}

JsonApi::JsonApi(std::shared_ptr<grpc::Channel> channel, std::filesystem::path jobs_dir)
    : channel_(std::move(channel)), stub_(v1::ChuteService::NewStub(channel_)), jobs_dir_(std::move(jobs_dir)) {}

Answer JsonApi::server_status(const std::string& authorization) {
  return unary(*stub_, &v1::ChuteService::Stub::GetServerStatus, authorization, v1::GetServerStatusRequest{});
}

Answer JsonApi::list_jobs(const std::string& authorization, const JobFilter& filter) {
  v1::ListJobsRequest req;
  req.set_page_size(1000);
  req.set_owner(filter.owner);
  req.set_sweep_id(filter.sweep_id);
  for (const auto& name : filter.states) {
    v1::Job::State state{};
    // A name that is no state goes to the service as STATE_UNSPECIFIED,
    // which it refuses (INVALID_ARGUMENT) as it refuses any bad filter.
    if (!v1::Job::State_Parse(name, &state))
      return failure(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                                  "state=" + name + " is no job state: allowed QUEUED, RUNNING, SUCCEEDED, FAILED, "
                                                    "CANCELLED"));
    req.add_states(state);
  }
  v1::ListJobsResponse all;
  for (int page = 0; page < kMaxPages; ++page) {
    v1::ListJobsResponse resp;
    auto ctx = call_context(authorization, kCallTimeout);
    const auto status = stub_->ListJobs(ctx.get(), req, &resp);
    if (!status.ok()) return failure(status);
    for (auto& j : *resp.mutable_jobs()) *all.add_jobs() = std::move(j);
    if (resp.next_page_token().empty()) break;
    req.set_page_token(resp.next_page_token());
    all.set_next_page_token(resp.next_page_token());  // left set only when pages remain unread
  }
  return {200, to_json(all)};
}

Answer JsonApi::list_sweeps(const std::string& authorization) {
  return unary(*stub_, &v1::ChuteService::Stub::ListSweeps, authorization, v1::ListSweepsRequest{});
}

Answer JsonApi::job(const std::string& authorization, const std::string& id) {
  v1::GetJobRequest req;
  req.set_job_id(id);
  return unary(*stub_, &v1::ChuteService::Stub::GetJob, authorization, req);
}

Answer JsonApi::sweep(const std::string& authorization, const std::string& id) {
  v1::GetSweepRequest req;
  req.set_sweep_id(id);
  return unary(*stub_, &v1::ChuteService::Stub::GetSweep, authorization, req);
}

Answer JsonApi::events(const std::string& authorization, const std::string& id, std::int64_t after_seq) {
  v1::WatchJobRequest req;
  req.set_job_id(id);
  req.set_after_seq(after_seq);
  auto ctx = call_context(authorization, kCallTimeout);
  auto reader = stub_->WatchJob(ctx.get(), req);
  v1::WatchJobResponse msg;
  std::string events;
  std::string snapshot;
  std::int64_t until = 0;
  bool done = false;
  while (!done && reader->Read(&msg)) {
    if (msg.has_snapshot()) {
      snapshot = to_json(msg.snapshot());
      until = msg.snapshot().last_seq();
      done = until <= after_seq || msg.snapshot().removed_time_unix_ms() > 0;
      continue;
    }
    if (!events.empty()) events += ',';
    events += to_json(msg.event());
    done = msg.event().seq() >= until;
  }
  // What was wanted has come: the live rest of the stream is not.
  if (done) ctx->TryCancel();
  const auto status = reader->Finish();
  if (snapshot.empty()) return failure(status.ok() ? grpc::Status(grpc::StatusCode::INTERNAL, "no snapshot") : status);
  if (!done && !status.ok()) return failure(status);
  return {200, "{\"snapshot\":" + snapshot + ",\"events\":[" + events + "]}"};
}

Answer JsonApi::profiles(const std::string& authorization, const std::string& id) {
  v1::GetJobRequest req;
  req.set_job_id(id);
  v1::Job job;
  auto ctx = call_context(authorization, kCallTimeout);
  const auto status = stub_->GetJob(ctx.get(), req, &job);
  if (!status.ok()) return failure(status);
  if (job.state() != v1::Job::SUCCEEDED)
    return failure(grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                                "job " + job.id() + " is " + v1::Job::State_Name(job.state()) +
                                    "; depth profiles exist once it has SUCCEEDED"));
  if (job.removed_time_unix_ms() > 0)
    return failure(grpc::Status(grpc::StatusCode::NOT_FOUND,
                                "the results of job " + job.id() + " were removed after the retention time"));
  RunResults results;
  try {
    results = read_results_file((jobs_dir_ / job.id() / job::kResultsFile).string());
  } catch (const std::exception& e) {
    return failure(grpc::Status(grpc::StatusCode::INTERNAL, e.what()));
  }
  const auto& p = results.profiles;
  std::string out = "{\"job_id\":\"" + job.id() + "\",";  // ids are [A-Za-z0-9-] (the route's pattern)
  append_array(out, "z", p.z);
  append_array(out, "phi", p.phi);
  append_array(out, "vx", p.vx);
  append_array(out, "shear_rate", p.shear_rate);
  append_array(out, "granular_temperature", p.granular_temperature);
  append_array(out, "n_c", p.n_c);
  append_array(out, "tau_c_mean_star", p.tau_c_mean_star);
  append_array(out, "omega", p.omega);
  // The rheology at mid-height (results.h5 /rheology), for a sweep's
  // Omega against gdot tau_l.
  const auto& r = results.rheology;
  out += "\"rheology\":{";
  append_field(out, "h_d", r.h);
  out += ',';
  append_field(out, "omega_mid", r.omega_mid);
  out += ',';
  append_field(out, "omega_mid_block_err", r.omega_mid_block_err);
  out += ',';
  append_field(out, "shear_rate_mid", r.shear_rate_mid);
  out += ',';
  append_field(out, "gdot_tau_l_mid", r.gdot_tau_l_mid);
  out += "}}";
  return {200, out};
}

}  // namespace chute::server::http
