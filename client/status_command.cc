// chute status ID...: state, progress and the latest Omega, <tau_c*>, tau_l.
#include <cstdio>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/job_text.h"
#include "client/remote.h"
#include "client/remote_commands.h"
#include "client/run_options.h"
#include "client/sweep_view.h"

namespace chute::cli {

int status_command(const std::vector<std::string>& args) {
  RemoteOptions ro;
  try {
    ro = parse_remote_options(args);
    if (!ro.help && ro.rest.empty()) throw UsageError("status: no job id given");
  } catch (const UsageError& e) {
    print_error(e.what());
    return kExitUsage;
  }
  if (ro.help) {
    std::fputs("usage: chute status ID... [REMOTE FLAGS]\n"
               "A sweep id (sw-...) shows each of its jobs on a line and a summary.\n", stdout);
    std::fputs(kRemoteFlagsUsage, stdout);
    return kExitOk;
  }
  Remote remote(ro);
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
    else std::printf("%s", job_details(job).c_str());
  }
  return kExitOk;
}

}  // namespace chute::cli
