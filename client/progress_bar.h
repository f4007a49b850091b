// A run's progress as text, the one renderer for `chute run` (the core's
// Progress, through ProgressBar) and `chute watch` (the daemon's
// JobProgress, through job_text.h): both become ProgressFigures, and every
// line is made from those. ProgressBar draws on stderr: on a terminal one
// line redrawn in place, otherwise (a log file, a pipe) a plain line every
// few seconds so that logs stay readable.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

#include "core/chute_run.h"

namespace chute::cli {

// What a progress line shows. `phase` is printable already (a daemon's is
// escaped by whoever fills it).
struct ProgressFigures {
  std::string phase;
  std::int64_t step = 0, total_steps = 0;
  double time_tau = 0.0;
  double steps_per_second = 0.0;
  double eta_seconds = -1.0;  // < 0: unknown
  bool steady = false;        // the flow passed the steady-state test
};
ProgressFigures figures_of(const Progress& progress);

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

// "equilibrate 1200/5000 steps ( 24%)  t = 0.12 tau  8.1k steps/s  ETA 0:04"
// (without the ETA unless `with_eta`; "  steady" once it is).
std::string progress_text(const ProgressFigures& figures, bool with_eta = true);
// progress_text() and, while sampling, the contact figures and Omega(h/2):
// the plain lines of `chute run`.
std::string describe_progress(const Progress& progress);
// The redrawn form: phase, a bar as wide as `columns` allows, the numbers.
std::string terminal_line(const ProgressFigures& figures, int columns);
// step / total_steps within [0, 1].
double fraction_done(const ProgressFigures& figures);
// Steps per second as "812", "8.1k", "1.2M".
std::string format_rate(double per_second);
// "[#####.....]" with `width` cells between the brackets.
std::string bar_cells(double fraction, int width);
// Seconds as M:SS or H:MM:SS.
std::string format_duration(double seconds);

}  // namespace chute::cli
