// chute cancel ID...: ends queued or running jobs as CANCELLED.
#include <cstdio>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/remote.h"
#include "client/remote_commands.h"
#include "client/sweep_view.h"
#include "client/usage_error.h"

namespace chute::cli {

namespace {

const char* const kUsage =
    "usage: chute cancel ID... [REMOTE FLAGS]\n"
    "A queued job ends at once; a running one after its current step.\n"
    "A sweep id (sw-...) cancels every unfinished job of the sweep.\n";

}  // namespace

int cancel_command(const std::vector<std::string>& args) {
  RemoteOptions ro;
  const auto parsed = parse_remote_command(args, kUsage, ro, [&] {
    if (!ro.help && ro.rest.empty()) throw UsageError("cancel: no job id given");
  });
  if (parsed) return *parsed;
  Remote remote(ro);
  for (const auto& id : ro.rest) {
    if (is_sweep_id(id)) {
      if (const int s = sweep_cancel(remote, id); s != kExitOk) return s;
      continue;
    }
    v1::CancelJobRequest req;
    req.set_job_id(id);
    v1::Job job;
    auto ctx = remote.context();
    const auto status = remote.stub().CancelJob(ctx.get(), req, &job);
    if (!status.ok()) return remote.fail(status, "cancel " + id);
    if (ro.json) std::printf("%s\n", to_json(job).c_str());
    else
      std::printf("%s %s%s\n", id.c_str(), state_text(job.state()).c_str(),
                  job.state() == v1::Job::RUNNING ? " (stopping)" : "");
  }
  return kExitOk;
}

}  // namespace chute::cli
