// chute watch ID: the live view of one job until it ends.
#include <cstdio>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/job_follow.h"
#include "client/remote.h"
#include "client/remote_commands.h"
#include "client/run_options.h"
#include "client/sweep_view.h"
#include "client/watch_view.h"

namespace chute::cli {

int watch_command(const std::vector<std::string>& args) {
  RemoteOptions ro;
  try {
    ro = parse_remote_options(args);
    if (!ro.help && ro.rest.size() != 1) throw UsageError("watch: expected one job id");
  } catch (const UsageError& e) {
    print_error(e.what());
    return kExitUsage;
  }
  if (ro.help) {
    std::fputs("usage: chute watch ID [REMOTE FLAGS]\n"
               "Shows the job live until it ends; with --json, every snapshot and event\n"
               "as one JSON line. Exit 0 if it SUCCEEDED, else 1.\n"
               "A sweep id (sw-...): one live line per job until all have ended\n"
               "(with --json, the sweep once a second); exit 0 if all SUCCEEDED.\n", stdout);
    std::fputs(kRemoteFlagsUsage, stdout);
    return kExitOk;
  }
  Remote remote(ro);
  if (is_sweep_id(ro.rest[0])) return sweep_watch(remote, ro.rest[0]);
  WatchView view(ro.json ? stdout : stderr, ro.json);
  const FollowResult r = follow_job(remote, ro.rest[0], [&](const v1::WatchJobResponse& m) { view.on(m); });
  view.finish();
  if (!r.reached_end) return remote.fail(r.error, "watch " + ro.rest[0]);
  return r.state == v1::Job::SUCCEEDED ? kExitOk : kExitFailure;
}

}  // namespace chute::cli
