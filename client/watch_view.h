// The live view of `chute watch`: on a terminal a block of lines redrawn in
// place (progress bar with ETA, phase, steps/s, Omega(h/2), <tau_c*>, tau_l,
// a small text histogram of P(tau_c*)); otherwise plain lines (state
// changes and logs as they come, progress every few seconds).
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

#include "chute/v1/chute_service.pb.h"

namespace chute::cli {

class WatchView {
 public:
  explicit WatchView(std::FILE* out, bool json);
  void on(const v1::WatchJobResponse& msg);
  void finish();

 private:
  void redraw();

  std::FILE* out_;
  bool json_, terminal_;
  std::string id_, name_;
  v1::Job::State state_ = v1::Job::STATE_UNSPECIFIED;
  v1::JobProgress progress_;
  v1::OmegaEstimate omega_;
  v1::LifetimeHistogram histogram_;
  int drawn_lines_ = 0;
  std::chrono::steady_clock::time_point last_plain_{};
};

}  // namespace chute::cli
