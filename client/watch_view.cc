#include "client/watch_view.h"

#include <unistd.h>

#include "client/job_text.h"
#include "client/progress_bar.h"
#include "client/remote.h"

namespace chute::cli {

WatchView::WatchView(std::FILE* out, bool json) : out_(out), json_(json), terminal_(!json && isatty(fileno(out))) {}

void WatchView::on(const v1::WatchJobResponse& msg) {
  if (json_) {
    std::fprintf(out_, "%s\n", to_json(msg).c_str());
    std::fflush(out_);
    return;
  }
  std::string line;  // printed above the redrawn block (or as is)
  if (msg.has_snapshot()) {
    const auto& j = msg.snapshot();
    id_ = j.id();
    name_ = j.name();
    state_ = j.state();
    if (j.live().has_progress()) progress_ = j.live().progress();
    if (j.live().has_omega()) omega_ = j.live().omega();
    if (j.live().has_histogram()) histogram_ = j.live().histogram();
    line = "job " + id_ + " (" + (name_.empty() ? "unnamed" : name_) + "): " + state_text(state_);
  } else {
    const auto& e = msg.event();
    if (e.has_state()) {
      state_ = e.state().state();
      line = "[" + std::to_string(e.seq()) + "] " + state_text(state_) + ": " + e.state().reason();
    } else if (e.has_log()) {
      line = "[" + std::to_string(e.seq()) + "] " + e.log().level() + ": " + e.log().text();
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

void WatchView::redraw() {
  std::string block;
  const double frac = progress_.total_steps() > 0
                          ? static_cast<double>(progress_.step()) / static_cast<double>(progress_.total_steps())
                          : 0.0;
  block += bar_cells(frac, 40) + " " + progress_text(progress_) + "\n";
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
    std::fprintf(out_, "%s | %s | %s\n", progress_text(progress_).c_str(), omega_text(omega_).c_str(),
                 lifetimes_text(histogram_).c_str());
    std::fputs(histogram_plot(histogram_, 8, 40).c_str(), out_);
  }
  std::fflush(out_);
}

}  // namespace chute::cli
