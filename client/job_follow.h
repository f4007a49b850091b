// Follows one job's WatchJob stream to its end, reconnecting with after_seq
// when the stream drops (daemon restarted, network), so that no event is
// lost or seen twice. Each stream has a deadline; a stream that reaches it
// is reopened the same way.
#pragma once

#include <functional>
#include <string>

#include "client/remote.h"

namespace chute::cli {

struct FollowResult {
  bool reached_end = false;  // the terminal state change arrived
  v1::Job::State state = v1::Job::STATE_UNSPECIFIED;
  std::string reason;
  grpc::Status error;  // why following stopped, when !reached_end
};

// `on_message` sees the snapshot of every (re)connection and each event
// once, in seq order; `on_lost` (if given) is told why, each time the
// connection is lost and following will reconnect (not when a stream is
// only reopened at its deadline). Gives up after `give_up_seconds` without
// a successful connection.
FollowResult follow_job(Remote& remote, const std::string& job_id,
                        const std::function<void(const v1::WatchJobResponse&)>& on_message,
                        double give_up_seconds = 60.0, double stream_deadline_seconds = 600.0,
                        const std::function<void(const grpc::Status&)>& on_lost = {});

}  // namespace chute::cli
