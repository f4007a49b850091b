// chute ls [--state S]... [--owner NAME]: the caller's jobs (an admin's:
// everybody's), oldest first, under a line that says how busy the daemon is.
#include <algorithm>
#include <cctype>
#include <cstdio>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/job_text.h"
#include "client/remote.h"
#include "client/remote_commands.h"
#include "client/sweep_view.h"
#include "client/terminal_text.h"
#include "client/usage_error.h"

namespace chute::cli {

namespace {

const char* const kUsage =
    "usage: chute ls [--state STATE]... [--owner NAME] [--sweep ID] [REMOTE FLAGS]\n"
    "       chute ls --sweeps [--owner NAME] [REMOTE FLAGS]\n"
    "Your jobs, oldest first; with an admin token everybody's, or NAME's with --owner.\n"
    "The first line says how busy chuted is (workers, jobs running and queued, per\n"
    "owner); then one line a job: id, state, progress (a queued job: its place in\n"
    "the queue, #1 starting next, and the estimated wait), submit time, how long it\n"
    "ran (or has been running), name and owner. --json prints only the jobs, one\n"
    "JSON object a line.\n"
    "  --state STATE       only jobs in STATE (queued, running, succeeded, failed,\n"
    "                      cancelled, in any case); repeat for several\n"
    "  --owner NAME        NAME's jobs (admins only, unless NAME is you)\n"
    "  --sweep ID          only the jobs of sweep ID\n"
    "  --sweeps            the sweeps instead, with their counts of jobs by state\n";

v1::Job::State parse_state(const std::string& text) {
  std::string upper = text;
  std::transform(upper.begin(), upper.end(), upper.begin(), [](unsigned char c) { return std::toupper(c); });
  v1::Job::State s;
  if (upper == "STATE_UNSPECIFIED" || !v1::Job::State_Parse(upper, &s))
    throw UsageError("--state " + printable(text) + ": not a state (queued, running, succeeded, failed, cancelled)");
  return s;
}

}  // namespace

int ls_command(const std::vector<std::string>& args) {
  RemoteOptions ro;
  v1::ListJobsRequest req;
  bool sweeps = false;
  const auto parsed = parse_remote_command(args, kUsage, ro, [&] {
    for (std::size_t i = 0; i < ro.rest.size(); ++i) {
      const std::string& a = ro.rest[i];
      if (a == "--state" && i + 1 < ro.rest.size()) req.add_states(parse_state(ro.rest[++i]));
      else if (a.rfind("--state=", 0) == 0) req.add_states(parse_state(a.substr(8)));
      else if (a == "--owner" && i + 1 < ro.rest.size()) req.set_owner(ro.rest[++i]);
      else if (a.rfind("--owner=", 0) == 0) req.set_owner(a.substr(8));
      else if (a == "--sweep" && i + 1 < ro.rest.size()) req.set_sweep_id(ro.rest[++i]);
      else if (a.rfind("--sweep=", 0) == 0) req.set_sweep_id(a.substr(8));
      else if (a == "--sweeps") sweeps = true;
      else throw UsageError("ls: unexpected argument " + printable(a));
    }
  });
  if (parsed) return *parsed;
  Remote remote(ro);
  if (sweeps) return list_sweeps(remote, req.owner());
  if (!req.sweep_id().empty()) {
    // An unknown sweep is an error, not an empty list.
    v1::Sweep sweep;
    if (const auto st = get_sweep(remote, req.sweep_id(), sweep); !st.ok()) return remote.fail(st, "ls --sweep");
  }
  if (!ro.json) {
    // A daemon without GetServerStatus (older) still lists its jobs.
    v1::ServerStatus st;
    auto ctx = remote.context();
    const auto status = remote.stub().GetServerStatus(ctx.get(), v1::GetServerStatusRequest(), &st);
    if (status.ok()) std::printf("%s\n", server_status_text(st).c_str());
    else if (status.error_code() != grpc::StatusCode::UNIMPLEMENTED) return remote.fail(status, "ls");
  }
  req.set_page_size(500);
  bool header = false;
  for (;;) {
    v1::ListJobsResponse resp;
    auto ctx = remote.context();
    const auto status = remote.stub().ListJobs(ctx.get(), req, &resp);
    if (!status.ok()) return remote.fail(status, "ls");
    const std::int64_t now = now_unix_ms();
    for (const auto& j : resp.jobs()) {
      if (ro.json) {
        std::printf("%s\n", to_json(j).c_str());
        continue;
      }
      if (!header) std::printf("%s\n", job_line_header().c_str());
      header = true;
      std::printf("%s\n", job_line(j, now).c_str());
    }
    if (resp.next_page_token().empty()) break;
    req.set_page_token(resp.next_page_token());
  }
  return kExitOk;
}

}  // namespace chute::cli
