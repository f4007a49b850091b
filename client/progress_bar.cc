#include "client/progress_bar.h"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace chute::cli {

namespace {

int terminal_columns(std::FILE* out) {
  winsize ws{};
  if (ioctl(fileno(out), TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0) return ws.ws_col;
  return 80;
}

}  // namespace

ProgressFigures figures_of(const Progress& p) {
  ProgressFigures f;
  f.phase = phase_name(p.phase);
  f.step = p.step;
  f.total_steps = p.total_steps;
  f.time_tau = p.time;
  f.steps_per_second = p.steps_per_second;
  f.eta_seconds = p.eta_seconds;
  f.steady = p.steady;
  return f;
}

double fraction_done(const ProgressFigures& f) {
  if (f.total_steps <= 0) return 0.0;
  return std::clamp(static_cast<double>(f.step) / static_cast<double>(f.total_steps), 0.0, 1.0);
}

std::string format_rate(double per_second) {
  char buf[32];
  if (per_second >= 1e6)
    std::snprintf(buf, sizeof buf, "%.1fM", per_second / 1e6);
  else if (per_second >= 1e3)
    std::snprintf(buf, sizeof buf, "%.1fk", per_second / 1e3);
  else
    std::snprintf(buf, sizeof buf, "%.0f", per_second);
  return buf;
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0.0) return "?";
  const auto total = static_cast<long long>(std::llround(seconds));
  char buf[32];
  if (total >= 3600)
    std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", total / 3600, total / 60 % 60, total % 60);
  else
    std::snprintf(buf, sizeof buf, "%lld:%02lld", total / 60, total % 60);
  return buf;
}

std::string bar_cells(double fraction, int width) {
  const int full = static_cast<int>(std::floor(std::clamp(fraction, 0.0, 1.0) * width));
  std::string cells = "[";
  cells.append(static_cast<std::size_t>(full), '#');
  cells.append(static_cast<std::size_t>(width - full), '.');
  cells += ']';
  return cells;
}

std::string progress_text(const ProgressFigures& f, bool with_eta) {
  char buf[160];
  std::snprintf(buf, sizeof buf, " %lld/%lld steps (%3.0f%%)  t = %.3g tau  %s steps/s",
                static_cast<long long>(f.step), static_cast<long long>(f.total_steps), 100.0 * fraction_done(f),
                f.time_tau, format_rate(f.steps_per_second).c_str());
  std::string line = f.phase;
  if (line.size() < 11) line.resize(11, ' ');
  line += buf;
  if (with_eta) line += "  ETA " + format_duration(f.eta_seconds);
  if (f.steady) line += "  steady";
  return line;
}

std::string describe_progress(const Progress& p) {
  char buf[256];
  std::string line = progress_text(figures_of(p));
  if (p.lifetimes > 0) {
    std::snprintf(buf, sizeof buf, "  n_c %.2f  <tau_c*> %.2f  tau_l* %.3g", p.n_c, p.mean_tau_star,
                  p.tau_l_star);
    line += buf;
    if (p.fit_ok) {
      std::snprintf(buf, sizeof buf, "  Omega(h/2) %.3g (kappa %.3g +- %.2g)", p.omega_mid, p.kappa, p.kappa_err);
      line += buf;
    }
  }
  return line;
}

std::string terminal_line(const ProgressFigures& f, int columns) {
  char tail[160];
  std::string head = f.phase;
  if (head.size() < 11) head.resize(11, ' ');
  head += ' ';
  std::snprintf(tail, sizeof tail, " %3.0f%% %lld/%lld t=%.3g tau %s steps/s ETA %s",
                100.0 * fraction_done(f), static_cast<long long>(f.step),
                static_cast<long long>(f.total_steps), f.time_tau,
                format_rate(f.steps_per_second).c_str(), format_duration(f.eta_seconds).c_str());
  // A line as wide as the terminal wraps, and \r then redraws only its last
  // part: the bar gets the room that is left, and goes if there is too little.
  const int room = columns - 1 - static_cast<int>(head.size() + std::strlen(tail));
  std::string line = head;
  if (room >= 12) line += bar_cells(fraction_done(f), std::min(40, room - 2));
  line += tail;
  if (static_cast<int>(line.size()) >= columns) line.resize(static_cast<std::size_t>(std::max(columns - 1, 0)));
  return line;
}

ProgressBar::ProgressBar(std::FILE* out, double plain_interval_seconds)
    : out_(out),
      terminal_(isatty(fileno(out)) != 0),
      plain_interval_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(plain_interval_seconds))) {}

void ProgressBar::update(const Progress& p) {
  if (terminal_) {
    std::fprintf(out_, "\r%s\x1b[K", terminal_line(figures_of(p), terminal_columns(out_)).c_str());
    drawn_ = true;
  } else {
    // The summary line follows the last snapshot, so "done" would repeat it.
    const auto now = std::chrono::steady_clock::now();
    const bool due = !drawn_ || p.phase != last_phase_ || now - last_plain_ >= plain_interval_;
    if (p.phase != Phase::kDone && due) {
      std::fprintf(out_, "chute: %s\n", describe_progress(p).c_str());
      last_plain_ = now;
      drawn_ = true;
    }
  }
  last_phase_ = p.phase;
  std::fflush(out_);
}

void ProgressBar::finish() {
  if (terminal_ && drawn_) std::fputc('\n', out_);
  drawn_ = false;
  std::fflush(out_);
}

}  // namespace chute::cli
