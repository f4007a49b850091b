// The live view of one job (chute watch, chute submit --watch). On a
// terminal: a block redrawn in place, headed by the job's id, name and
// state (with its queue place while queued, "reconnecting..." while the
// connection is lost), which follows the state to the end. Elsewhere (a
// pipe, a log): the header once, each state change and log line, a
// progress line every few seconds, and the header again with the final
// state. --json: every message as one JSON line. Every string the daemon
// sent is escaped (terminal_text.h).
#pragma once

#include <chrono>
#include <cstdio>
#include <optional>
#include <string>

#include "chute/v1/chute_service.pb.h"

namespace chute::cli {

class WatchView {
 public:
  // `terminal`: whether to redraw in place; by default whether `out` is one.
  explicit WatchView(std::FILE* out, bool json, std::optional<bool> terminal = std::nullopt);
  void on(const v1::WatchJobResponse& msg);
  // The connection was lost (`why`); following reconnects.
  void on_connection_lost(const std::string& why);
  // A fresh GetJob of the job while it is queued: its queue place moves
  // as the jobs before it start (the stream carries no such events).
  void on_queue_place(const v1::Job& job);
  bool queued() const { return state_ == v1::Job::QUEUED; }
  void finish();

 private:
  void redraw();
  std::string header() const;

  std::FILE* out_;
  bool json_, terminal_;
  std::string id_, name_, reason_;
  v1::Job::State state_ = v1::Job::STATE_UNSPECIFIED;
  int queue_position_ = 0;
  double queue_eta_ = 0;
  bool reconnecting_ = false;
  v1::JobProgress progress_;
  v1::OmegaEstimate omega_;
  v1::LifetimeHistogram histogram_;
  int drawn_lines_ = 0;
  std::chrono::steady_clock::time_point last_plain_{};
};

}  // namespace chute::cli
