// chute watch ID: the live view of one job until it ends.
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <thread>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/job_follow.h"
#include "client/remote.h"
#include "client/remote_commands.h"
#include "client/sweep_view.h"
#include "client/usage_error.h"
#include "client/watch_view.h"

namespace chute::cli {

namespace {
constexpr int kQueuePollSeconds = 3;
const char* const kUsage =
    "usage: chute watch ID [REMOTE FLAGS]\n"
    "Shows the job live until it ends, on stderr: a header with its id, name and\n"
    "state (while queued, its place in the queue and the estimated wait), its\n"
    "state changes and log lines, progress, Omega(h/2) and P(tau_c*). A lost\n"
    "connection shows 'reconnecting...'; watching goes on where it stopped, each\n"
    "event shown once. With --json, every snapshot and event as one JSON line on\n"
    "stdout. Exit 0 if it SUCCEEDED, else 1.\n"
    "A sweep id (sw-...): one live line per job until all have ended\n"
    "(with --json, the sweep once a second); exit 0 if all SUCCEEDED.\n";

}  // namespace

int watch_command(const std::vector<std::string>& args) {
  RemoteOptions ro;
  const auto parsed = parse_remote_command(args, kUsage, ro, [&] {
    if (!ro.help && ro.rest.size() != 1) throw UsageError("watch: expected one job id");
  });
  if (parsed) return *parsed;
  Remote remote(ro);
  if (is_sweep_id(ro.rest[0])) return sweep_watch(remote, ro.rest[0]);
  WatchView view(ro.json ? stdout : stderr, ro.json);
  // The view is shared by the stream and the poller below.
  std::mutex mutex;
  std::condition_variable stop;
  bool done = false;
  // While the job is queued, its place is asked for every few seconds.
  std::thread poller;
  if (!ro.json)
    poller = std::thread([&] {
      std::unique_lock lock(mutex);
      while (!stop.wait_for(lock, std::chrono::seconds(kQueuePollSeconds), [&] { return done; })) {
        if (!view.queued()) continue;
        lock.unlock();
        v1::GetJobRequest req;
        req.set_job_id(ro.rest[0]);
        v1::Job job;
        auto ctx = remote.context();
        const bool ok = remote.stub().GetJob(ctx.get(), req, &job).ok();
        lock.lock();
        if (ok && !done) view.on_queue_place(job);
      }
    });
  const FollowResult r = follow_job(
      remote, ro.rest[0],
      [&](const v1::WatchJobResponse& m) {
        std::lock_guard lock(mutex);
        view.on(m);
      },
      60.0, 600.0,
      [&](const grpc::Status& why) {
        std::lock_guard lock(mutex);
        view.on_connection_lost(why.error_message());
      });
  {
    std::lock_guard lock(mutex);
    done = true;
  }
  stop.notify_all();
  if (poller.joinable()) poller.join();
  view.finish();
  if (!r.reached_end) return remote.fail(r.error, "watch " + ro.rest[0]);
  return r.state == v1::Job::SUCCEEDED ? kExitOk : kExitFailure;
}

}  // namespace chute::cli
