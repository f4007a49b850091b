#include "client/submit_and_follow.h"

#include <unistd.h>

#include <random>
#include <sstream>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/job_follow.h"
#include "client/terminal_text.h"
#include "client/usage_error.h"
#include "client/watch_view.h"

namespace chute::cli {

std::string new_request_id() {
  char host[256] = "host";
  gethostname(host, sizeof host - 1);
  std::random_device rd;
  std::ostringstream s;
  s << host << "-" << getpid() << "-" << std::hex << rd() << rd();
  return s.str();
}

v1::DataFile data_file(const InitialState& state) {
  v1::DataFile f;
  f.set_name(state.name);
  f.set_content(state.content);
  f.set_sha256_hex(state.sha256_hex);
  return f;
}

int parse_priority(const std::string& text) {
  std::size_t used = 0;
  int p = 0;
  try {
    p = std::stoi(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty()) throw UsageError("--priority " + text + ": expected an integer");
  return p;
}

namespace {

// "jobs[3]: spec.contact..." from SubmitJobs names the spec by its index:
// here that becomes its file.
std::string name_the_file(const std::string& message, const std::vector<SpecFile>& specs) {
  if (message.rfind("jobs[", 0) != 0) return message;
  const auto close = message.find("]: ");
  if (close == std::string::npos) return message;
  std::size_t index = 0;
  try {
    index = std::stoul(message.substr(5, close - 5));
  } catch (const std::exception&) {
    return message;
  }
  if (index >= specs.size()) return message;
  return specs[index].path + ": " + message.substr(close + 3);
}

}  // namespace

int submit_and_follow(Remote& remote, const std::vector<SpecFile>& specs, const SubmitFlags& flags) {
  v1::SubmitJobsRequest batch;
  for (const auto& s : specs) {
    auto& req = *batch.add_jobs();
    req.set_request_id(new_request_id());
    req.set_owner(flags.owner);  // empty: chuted makes the caller the owner
    req.set_priority(flags.priority);
    *req.mutable_spec() = s.spec;
    if (s.initial_state) *req.mutable_initial_state() = data_file(*s.initial_state);
  }
  std::vector<v1::SubmitJobResponse> created;
  grpc::Status status;
  for (int attempt = 0; attempt < 2; ++attempt) {
    auto ctx = remote.context();
    created.clear();
    if (batch.jobs_size() == 1) {
      // One spec keeps to SubmitJob, which every chuted serves.
      v1::SubmitJobResponse resp;
      status = remote.stub().SubmitJob(ctx.get(), batch.jobs(0), &resp);
      created.push_back(std::move(resp));
    } else {
      v1::SubmitJobsResponse resp;
      status = remote.stub().SubmitJobs(ctx.get(), batch, &resp);
      created.assign(resp.jobs().begin(), resp.jobs().end());
    }
    if (status.error_code() != grpc::StatusCode::DEADLINE_EXCEEDED) break;
  }
  if (!status.ok()) {
    const std::string what = specs.size() == 1 ? "submit " + specs[0].path : "submit";
    const grpc::Status named(status.error_code(),
                             specs.size() == 1 ? status.error_message() : name_the_file(status.error_message(), specs));
    if (specs.size() > 1) {
      const int rc = remote.fail(named, what);
      std::fprintf(stderr, "chute: none of the %zu jobs was submitted\n", specs.size());
      return rc;
    }
    return remote.fail(named, what);
  }
  std::vector<std::string> ids;
  for (const auto& resp : created) {
    ids.push_back(resp.job().id());
    if (remote.options().json) std::printf("%s\n", to_json(resp).c_str());
    else std::printf("%s\n", printable(resp.job().id()).c_str());
  }
  std::fflush(stdout);
  return follow_jobs(remote, ids, flags);
}

int follow_jobs(Remote& remote, const std::vector<std::string>& ids, const SubmitFlags& flags) {
  if (!flags.wait && !flags.watch) return kExitOk;
  bool all_ok = true;
  for (const auto& id : ids) {
    WatchView view(stderr, false);
    const auto on = [&](const v1::WatchJobResponse& m) {
      if (flags.watch) view.on(m);
    };
    const auto on_lost = [&](const grpc::Status& why) {
      if (flags.watch) view.on_connection_lost(why.error_message());
    };
    const FollowResult r = follow_job(remote, id, on, 60.0, 600.0, on_lost);
    if (flags.watch) view.finish();
    if (!r.reached_end) return remote.fail(r.error, "watch " + printable(id));
    if (r.state != v1::Job::SUCCEEDED) all_ok = false;
    if (remote.options().json)
      std::printf("{\"job_id\":\"%s\",\"state\":\"%s\"}\n", printable(id).c_str(), state_text(r.state).c_str());
    else
      std::fprintf(stderr, "chute: job %s %s (%s)\n", printable(id).c_str(), state_text(r.state).c_str(),
                   printable(r.reason, 400).c_str());
  }
  return all_ok ? kExitOk : kExitFailure;
}

}  // namespace chute::cli
