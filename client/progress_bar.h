// Renders the core's progress snapshots on stderr: on a terminal as one
// line redrawn in place, otherwise (a log file, a pipe) as a plain line
// every few seconds so that logs stay readable.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

#include "core/chute_run.h"

namespace chute::cli {

class ProgressBar {
 public:
  explicit ProgressBar(std::FILE* out, double plain_interval_seconds = 5.0);
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void update(const Progress& progress);
  // Ends the redrawn line so that what follows starts on a fresh one.
  void finish();

 private:
  std::FILE* out_;
  bool terminal_;
  std::chrono::steady_clock::duration plain_interval_;
  std::chrono::steady_clock::time_point last_plain_{};
  bool drawn_ = false;
  Phase last_phase_ = Phase::kDone;
};

// "equilibrate 1200/5000 steps (24%)  t = 0.12 tau  8.1k steps/s  ETA 0:04",
// the text both forms share.
std::string describe_progress(const Progress& progress);
// The redrawn form: phase, a bar as wide as `columns` allows, the numbers.
std::string terminal_line(const Progress& progress, int columns);
// "[#####.....]" with `width` cells between the brackets.
std::string bar_cells(double fraction, int width);
// Seconds as M:SS or H:MM:SS.
std::string format_duration(double seconds);

}  // namespace chute::cli
