#include "client/watch_view.h"

#include <unistd.h>

#include "client/job_text.h"
#include "client/progress_bar.h"
#include "client/remote.h"
#include "client/terminal_text.h"
#include "proto/chute/v1/job_state.h"

namespace chute::cli {

WatchView::WatchView(std::FILE* out, bool json, std::optional<bool> terminal)
    : out_(out), json_(json), terminal_(!json && terminal.value_or(isatty(fileno(out)) != 0)) {}

std::string WatchView::header() const {
  std::string h = "job " + printable(id_, 40) + " (" + (name_.empty() ? "unnamed" : printable(name_, kMaxNameEcho)) +
                  "): " + v1::Job::State_Name(state_);
  if (state_ == v1::Job::QUEUED && queue_position_ > 0) {
    h += "  #" + std::to_string(queue_position_) + " in the queue";
    if (queue_eta_ > 0) h += ", starts in ~" + format_duration(queue_eta_);
  }
  // Why it ended; or where it waits outside chuted's queue ("waiting in
  // Slurm: Resources (job 12)").
  if (!reason_.empty() && (is_terminal(state_) || waits_outside_queue(state_, queue_position_)))
    h += " (" + printable(reason_, kMaxReasonEcho) + ")";
  if (reconnecting_) h += "  [reconnecting\u2026]";
  return h;
}

void WatchView::on(const v1::WatchJobResponse& msg) {
  if (json_) {
    std::fprintf(out_, "%s\n", to_json(msg).c_str());
    std::fflush(out_);
    return;
  }
  std::string line;  // printed above the redrawn block (or as is)
  if (msg.has_snapshot()) {
    const auto& j = msg.snapshot();
    // The first snapshot heads the view; one after a reconnection only
    // brings it up to date (the events it missed follow), so that nothing
    // is printed twice.
    const bool first = id_.empty();
    const bool was_reconnecting = reconnecting_;
    id_ = j.id();
    name_ = j.name();
    state_ = j.state();
    reason_ = j.reason();
    queue_position_ = j.queue_position();
    queue_eta_ = j.eta_seconds();
    reconnecting_ = false;
    if (j.live().has_progress()) progress_ = j.live().progress();
    if (j.live().has_omega()) omega_ = j.live().omega();
    if (j.live().has_histogram()) histogram_ = j.live().histogram();
    if (!terminal_) {
      if (first) line = header();
      else if (was_reconnecting) line = "reconnected";
    }
  } else {
    const auto& e = msg.event();
    if (e.has_state()) {
      state_ = e.state().state();
      reason_ = e.state().reason();
      queue_position_ = 0;
      line = "[" + std::to_string(e.seq()) + "] " + v1::Job::State_Name(state_) + ": " +
             printable(e.state().reason(), kMaxReasonEcho);
    } else if (e.has_log()) {
      line = "[" + std::to_string(e.seq()) + "] " + printable(e.log().level(), 16) + ": " +
             printable(e.log().text(), kMaxReasonEcho);
    } else if (e.has_progress()) {
      progress_ = e.progress();
    } else if (e.has_omega()) {
      omega_ = e.omega();
    } else if (e.has_histogram()) {
      histogram_ = e.histogram();
    }
  }
  if (terminal_) {
    // Erase the block, print the new line, draw the block again.
    for (int i = 0; i < drawn_lines_; ++i) std::fputs("\033[1A\033[2K", out_);
    drawn_lines_ = 0;
    if (!line.empty()) std::fprintf(out_, "%s\n", line.c_str());
    redraw();
  } else {
    if (!line.empty()) std::fprintf(out_, "%s\n", line.c_str());
    const auto now = std::chrono::steady_clock::now();
    if (msg.has_event() && msg.event().has_progress() && now - last_plain_ > std::chrono::seconds(5)) {
      last_plain_ = now;
      std::fprintf(out_, "%s | %s | %s\n", progress_text(progress_).c_str(), omega_text(omega_).c_str(),
                   lifetimes_text(histogram_).c_str());
    }
  }
  std::fflush(out_);
}

void WatchView::on_connection_lost(const std::string& why) {
  if (json_ || reconnecting_) return;
  reconnecting_ = true;
  if (terminal_) {
    for (int i = 0; i < drawn_lines_; ++i) std::fputs("\033[1A\033[2K", out_);
    drawn_lines_ = 0;
    redraw();
  } else {
    std::fprintf(out_, "connection lost (%s); reconnecting\u2026\n", printable(why).c_str());
  }
  std::fflush(out_);
}

void WatchView::on_queue_place(const v1::Job& job) {
  if (json_ || state_ != v1::Job::QUEUED || job.state() != v1::Job::QUEUED) return;
  const bool moved = job.queue_position() != queue_position_;
  queue_position_ = job.queue_position();
  reason_ = job.reason();  // a held job's changes with Slurm's (its log event told a pipe)
  queue_eta_ = job.eta_seconds();
  if (terminal_) {
    for (int i = 0; i < drawn_lines_; ++i) std::fputs("\033[1A\033[2K", out_);
    drawn_lines_ = 0;
    redraw();
  } else if (moved && queue_position_ > 0) {
    // A pipe gets a line only when the place changes, not every poll.
    std::fprintf(out_, "queue: #%d%s\n", queue_position_,
                 queue_eta_ > 0 ? (", starts in ~" + format_duration(queue_eta_)).c_str() : "");
  }
  std::fflush(out_);
}

void WatchView::redraw() {
  std::string block = header() + "\n";
  const bool running = state_ == v1::Job::RUNNING;
  const ProgressFigures figures = figures_of(progress_);
  block += bar_cells(fraction_done(figures), 40) + " " + progress_text(figures, running) + "\n";
  block += omega_text(omega_) + "\n";
  block += lifetimes_text(histogram_) + "\n";
  block += histogram_plot(histogram_, 8, 40);
  for (char c : block)
    if (c == '\n') ++drawn_lines_;
  std::fputs(block.c_str(), out_);
}

void WatchView::finish() {
  // Nothing received (the watch was refused): nothing to sum up, so that the
  // error stays the only line.
  if (json_ || id_.empty()) return;
  if (!terminal_) {
    std::fprintf(out_, "%s | %s | %s\n", progress_text(progress_, false).c_str(), omega_text(omega_).c_str(),
                 lifetimes_text(histogram_).c_str());
    std::fputs(histogram_plot(histogram_, 8, 40).c_str(), out_);
    std::fprintf(out_, "%s\n", header().c_str());
  }
  std::fflush(out_);
}

}  // namespace chute::cli
