#include "client/submit_jobs.h"


#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/job_follow.h"
#include "client/run_options.h"
#include "client/terminal_text.h"
#include "client/watch_view.h"
#include "server/job/job_spec_json.h"

namespace chute::cli {

namespace fs = std::filesystem;

v1::JobSpec read_spec_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || fs::is_directory(path)) throw std::runtime_error(path + ": cannot read: " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  v1::JobSpec spec;
  try {
    spec = job::parse_job_spec_json(text.str());
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  auto& g = *spec.mutable_geometry();
  if (g.has_initial_state_lammps_data()) {
    fs::path data = g.initial_state_lammps_data();
    if (data.is_relative()) data = fs::path(path).parent_path() / data;
    g.set_initial_state_lammps_data(fs::absolute(data).lexically_normal().string());
  }
  return spec;
}

namespace {

std::string new_request_id() {
  char host[256] = "host";
  gethostname(host, sizeof host - 1);
  std::random_device rd;
  std::ostringstream s;
  s << host << "-" << getpid() << "-" << std::hex << rd() << rd();
  return s.str();
}

}  // namespace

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

int submit_and_follow(Remote& remote, const std::vector<v1::JobSpec>& specs, const SubmitFlags& flags) {
  std::vector<std::string> ids;
  for (const auto& spec : specs) {
    v1::SubmitJobRequest req;
    req.set_request_id(new_request_id());
    req.set_owner(flags.owner);  // empty: chuted makes the caller the owner
    req.set_priority(flags.priority);
    *req.mutable_spec() = spec;
    v1::SubmitJobResponse resp;
    grpc::Status status;
    for (int attempt = 0; attempt < 2; ++attempt) {
      auto ctx = remote.context();
      status = remote.stub().SubmitJob(ctx.get(), req, &resp);
      if (status.error_code() != grpc::StatusCode::DEADLINE_EXCEEDED) break;
    }
    if (!status.ok()) return remote.fail(status, "submit " + (spec.name().empty() ? "job" : spec.name()));
    ids.push_back(resp.job().id());
    if (remote.options().json) std::printf("%s\n", to_json(resp).c_str());
    else std::printf("%s\n", printable(resp.job().id()).c_str());
    std::fflush(stdout);
  }
  if (!flags.wait && !flags.watch) return kExitOk;
  bool all_ok = true;
  for (const auto& id : ids) {
    WatchView view(stderr, false);
    const auto on = [&](const v1::WatchJobResponse& m) {
      if (flags.watch) view.on(m);
    };
    const FollowResult r = follow_job(remote, id, on);
    if (flags.watch) view.finish();
    if (!r.reached_end) return remote.fail(r.error, "watch " + id);
    if (r.state != v1::Job::SUCCEEDED) all_ok = false;
    if (remote.options().json)
      std::printf("{\"job_id\":\"%s\",\"state\":\"%s\"}\n", id.c_str(), state_text(r.state).c_str());
    else
      std::fprintf(stderr, "chute: job %s %s (%s)\n", printable(id).c_str(), state_text(r.state).c_str(),
                   printable(r.reason, 400).c_str());
  }
  return all_ok ? kExitOk : kExitFailure;
}

}  // namespace chute::cli
