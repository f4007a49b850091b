#include "client/job_follow.h"

#include <chrono>
#include <thread>

#include "proto/chute/v1/job_state.h"

namespace chute::cli {

FollowResult follow_job(Remote& remote, const std::string& job_id,
                        const std::function<void(const v1::WatchJobResponse&)>& on_message,
                        double give_up_seconds, double stream_deadline_seconds,
                        const std::function<void(const grpc::Status&)>& on_lost) {
  using Clock = std::chrono::steady_clock;
  FollowResult result;
  std::int64_t after = 0;
  auto last_contact = Clock::now();
  double backoff = 0.2;
  for (;;) {
    auto ctx = remote.context(stream_deadline_seconds);
    v1::WatchJobRequest req;
    req.set_job_id(job_id);
    req.set_after_seq(after);
    auto reader = remote.stub().WatchJob(ctx.get(), req);
    v1::WatchJobResponse msg;
    bool got_any = false;
    while (reader->Read(&msg)) {
      got_any = true;
      last_contact = Clock::now();
      backoff = 0.2;
      if (msg.has_snapshot()) {
        result.state = msg.snapshot().state();
        result.reason = msg.snapshot().reason();
      } else if (msg.has_event()) {
        if (msg.event().seq() <= after) continue;  // never twice
        after = msg.event().seq();
        if (msg.event().has_state()) {
          result.state = msg.event().state().state();
          result.reason = msg.event().state().reason();
        }
      }
      on_message(msg);
      // Not sticky: an extended job's log holds an earlier terminal state
      // change, and the job's end is its last one.
      if (msg.has_event() && msg.event().has_state())
        result.reached_end = is_terminal(msg.event().state().state());
    }
    const grpc::Status status = reader->Finish();
    if (result.reached_end) return result;
    if (status.ok() && got_any && is_terminal(result.state)) {
      // Already finished before after_seq: nothing more will come.
      result.reached_end = true;
      return result;
    }
    const auto code = status.error_code();
    // A failed TLS handshake (wrong CA, certificate for another host) fails
    // the same way every time: say so now rather than after give_up_seconds.
    const bool tls_refused = code == grpc::StatusCode::UNAVAILABLE &&
                             status.error_message().find("andshake") != std::string::npos;
    const bool retry = !tls_refused && (status.ok() || code == grpc::StatusCode::UNAVAILABLE ||
                       code == grpc::StatusCode::DEADLINE_EXCEEDED || code == grpc::StatusCode::CANCELLED ||
                       code == grpc::StatusCode::INTERNAL || code == grpc::StatusCode::UNKNOWN);
    const double waited = std::chrono::duration<double>(Clock::now() - last_contact).count();
    if (!retry || waited > give_up_seconds) {
      result.error = status.ok() ? grpc::Status(grpc::StatusCode::UNAVAILABLE, "stream ended early") : status;
      return result;
    }
    // A stream that only ran out its deadline is reopened, not lost.
    const bool reopened = code == grpc::StatusCode::DEADLINE_EXCEEDED && got_any;
    if (on_lost && !reopened) on_lost(status.ok() ? grpc::Status(grpc::StatusCode::UNAVAILABLE, "stream ended early") : status);
    std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<long long>(backoff * 1000)));
    backoff = std::min(backoff * 2, 2.0);
  }
}

}  // namespace chute::cli
