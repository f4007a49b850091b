// chute ls [--state S]... [--owner NAME]: the caller's jobs (an admin's:
// everybody's), oldest first.
#include <cstdio>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/job_text.h"
#include "client/remote.h"
#include "client/remote_commands.h"
#include "client/run_options.h"
#include "client/sweep_view.h"

namespace chute::cli {

int ls_command(const std::vector<std::string>& args) {
  RemoteOptions ro;
  v1::ListJobsRequest req;
  bool sweeps = false;
  try {
    ro = parse_remote_options(args);
    for (std::size_t i = 0; i < ro.rest.size(); ++i) {
      const std::string& a = ro.rest[i];
      if (a == "--state" && i + 1 < ro.rest.size()) {
        v1::Job::State s;
        if (!v1::Job::State_Parse(ro.rest[++i], &s)) throw UsageError("--state " + ro.rest[i] + ": not a state (QUEUED, RUNNING, SUCCEEDED, FAILED, CANCELLED)");
        req.add_states(s);
      } else if (a == "--owner" && i + 1 < ro.rest.size()) req.set_owner(ro.rest[++i]);
      else if (a == "--sweep" && i + 1 < ro.rest.size()) req.set_sweep_id(ro.rest[++i]);
      else if (a == "--sweeps") sweeps = true;
      else throw UsageError("ls: unexpected argument " + a);
    }
  } catch (const UsageError& e) {
    print_error(e.what());
    return kExitUsage;
  }
  if (ro.help) {
    std::fputs("usage: chute ls [--state STATE]... [--owner NAME] [--sweep ID] [REMOTE FLAGS]\n"
               "       chute ls --sweeps [--owner NAME] [REMOTE FLAGS]\n"
               "Your jobs, oldest first; with an admin token everybody's, or NAME's with --owner.\n"
               "  --sweep ID  only the jobs of sweep ID\n"
               "  --sweeps    the sweeps instead, with their counts of jobs by state\n",
               stdout);
    std::fputs(kRemoteFlagsUsage, stdout);
    return kExitOk;
  }
  Remote remote(ro);
  if (sweeps) return list_sweeps(remote, req.owner());
  if (!req.sweep_id().empty()) {
    // An unknown sweep is an error, not an empty list.
    v1::Sweep sweep;
    if (const auto st = get_sweep(remote, req.sweep_id(), sweep); !st.ok()) return remote.fail(st, "ls --sweep");
  }
  req.set_page_size(500);
  for (;;) {
    v1::ListJobsResponse resp;
    auto ctx = remote.context();
    const auto status = remote.stub().ListJobs(ctx.get(), req, &resp);
    if (!status.ok()) return remote.fail(status, "ls");
    for (const auto& j : resp.jobs()) {
      if (ro.json) std::printf("%s\n", to_json(j).c_str());
      else std::printf("%s\n", job_line(j).c_str());
    }
    if (resp.next_page_token().empty()) break;
    req.set_page_token(resp.next_page_token());
  }
  return kExitOk;
}

}  // namespace chute::cli
