// chute status [ID...]: each job's state, queue place, times, progress and
// the latest Omega, <tau_c*>, tau_l; without an id, how busy chuted is.
#include <cstdio>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/job_text.h"
#include "client/remote.h"
#include "client/remote_commands.h"
#include "client/sweep_view.h"
#include "client/usage_error.h"

namespace chute::cli {

namespace {

const char* const kUsage =
    "usage: chute status [ID...] [REMOTE FLAGS]\n"
    "Each job: state and reason, its place in the queue and the estimated wait\n"
    "(a queued job), submit, start and end times, progress and ETA (a running\n"
    "job), and the latest Omega(h/2), <tau_c*> and tau_l*.\n"
    "Without an ID: how busy chuted is (its version, workers, jobs running and\n"
    "queued, per owner); any user may ask.\n"
    "A sweep id (sw-...) shows each of its jobs on a line and a summary.\n";

int server_status(Remote& remote) {
  v1::ServerStatus st;
  auto ctx = remote.context();
  const auto status = remote.stub().GetServerStatus(ctx.get(), v1::GetServerStatusRequest(), &st);
  if (!status.ok()) return remote.fail(status, "status");
  if (remote.options().json) std::printf("%s\n", to_json(st).c_str());
  else std::printf("%s\n", server_status_text(st).c_str());
  return kExitOk;
}

}  // namespace

int status_command(const std::vector<std::string>& args) {
  RemoteOptions ro;
  if (const auto parsed = parse_remote_command(args, kUsage, ro)) return *parsed;
  Remote remote(ro);
  if (ro.rest.empty()) return server_status(remote);
  for (const auto& id : ro.rest) {
    if (is_sweep_id(id)) {
      if (const int s = sweep_status(remote, id); s != kExitOk) return s;
      continue;
    }
    v1::GetJobRequest req;
    req.set_job_id(id);
    v1::Job job;
    auto ctx = remote.context();
    const auto status = remote.stub().GetJob(ctx.get(), req, &job);
    if (!status.ok()) return remote.fail(status, "status " + id);
    if (ro.json) std::printf("%s\n", to_json(job).c_str());
    else std::printf("%s", job_details(job, now_unix_ms()).c_str());
  }
  return kExitOk;
}

}  // namespace chute::cli
