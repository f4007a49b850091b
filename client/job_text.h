// Jobs and their live statistics as text for people.
#pragma once

#include <cstdint>
#include <string>

#include "chute/v1/chute_service.pb.h"
#include "client/progress_bar.h"

namespace chute::cli {

// Every string the daemon sent (id, name, owner, reason, phase) goes
// through printable() (terminal_text.h): escaped, and cut at these lengths.
inline constexpr std::size_t kMaxNameEcho = 120;
inline constexpr std::size_t kMaxReasonEcho = 400;

// "j1a2b3c4d5e  RUNNING  sample 40%  2026-12-18 07:16  0:42  tiny  (owner alice)";
// a queued job shows "#3 in ~4:10" (its queue position and ETA) instead of
// its progress. Durations count to `now_ms` for a running job.
std::string job_line(const v1::Job& job, std::int64_t now_ms);
// The column titles above job_line()s.
std::string job_line_header();
// Several lines: state and reason, queue position and ETA, times,
// progress, Omega(h/2), <tau_c*>, tau_l.
std::string job_details(const v1::Job& job, std::int64_t now_ms);
// "chuted 0.1.0: 2 workers, 2 running, 5 queued (alice 1 running 4 queued; bob ...)"
std::string server_status_text(const v1::ServerStatus& status);
// The name, escaped and cut, or "(unnamed)".
std::string job_name_text(const v1::Job& job);
// "#3 in ~4:10" for a queued job with a known position; "" otherwise.
std::string queue_text(const v1::Job& job);
// Queued but not in chuted's own queue (no place in it): handed to an
// executor where it waits (Slurm's queue); its reason says where and why.
inline bool waits_outside_queue(v1::Job::State state, std::int64_t queue_position) {
  return state == v1::Job::QUEUED && queue_position <= 0;
}
// The daemon's progress in the one renderer's terms (progress_bar.h), its
// phase escaped.
ProgressFigures figures_of(const v1::JobProgress& p);
// progress_text() of those: "sample      1200/5000 steps ( 24%)  t = 0.12
// tau  8.1k steps/s  ETA 0:04" (without the ETA for a job not running).
std::string progress_text(const v1::JobProgress& p, bool with_eta = true);
// "Omega(h/2) = 0.31 (kappa 1.2 +- 0.1, beta 3.4 +- 0.2, h = 12.0 d)"
std::string omega_text(const v1::OmegaEstimate& o);
// "<tau_c*> = 2.31  tau_l* = 41.2  n_c = 2.9  (1234 contacts)"
std::string lifetimes_text(const v1::LifetimeHistogram& h);
// P(tau_c*) as rows of '#' bars on a log scale (at most `rows` rows,
// merged bins), empty when the histogram has no bins.
std::string histogram_plot(const v1::LifetimeHistogram& h, int rows = 10, int width = 40);

}  // namespace chute::cli
