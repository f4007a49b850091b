// chute watch's view on a terminal (forced, into a memory stream): the
// redrawn header follows the job's state to the end, a lost connection
// shows "reconnecting" there, and a reconnection prints nothing twice.
#include "client/watch_view.h"

#include <gtest/gtest.h>

#include "client/job_text.h"
#include "client/progress_bar.h"

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace chute::cli {
namespace {

// The screen a terminal would show: lines, with "ESC[1A ESC[2K" (cursor up,
// erase the line) taking back the last line.
std::vector<std::string> screen_of(const std::string& out) {
  std::vector<std::string> lines;
  std::string current;
  const std::string up_erase = "\033[1A\033[2K";
  for (std::size_t i = 0; i < out.size();) {
    if (out.compare(i, up_erase.size(), up_erase) == 0) {
      if (!lines.empty()) lines.pop_back();
      i += up_erase.size();
    } else if (out[i] == '\n') {
      lines.push_back(current);
      current.clear();
      ++i;
    } else {
      current += out[i++];
    }
  }
  return lines;
}

class Capture {
 public:
  Capture() : file_(open_memstream(&buffer_, &size_)) {}
  ~Capture() {
    std::fclose(file_);
    std::free(buffer_);
  }
  std::FILE* file() { return file_; }
  std::string text() {
    std::fflush(file_);
    return std::string(buffer_, size_);
  }

 private:
  char* buffer_ = nullptr;
  std::size_t size_ = 0;
  std::FILE* file_;
};

v1::WatchJobResponse snapshot(v1::Job::State state) {
  v1::WatchJobResponse m;
  auto* j = m.mutable_snapshot();
  j->set_id("j0123456789");
  j->set_name("tiny\x1b[2J");
  j->set_state(state);
  if (state == v1::Job::QUEUED) {
    j->set_queue_position(2);
    j->set_eta_seconds(75);
  }
  return m;
}

v1::WatchJobResponse state_event(std::int64_t seq, v1::Job::State state, const std::string& reason) {
  v1::WatchJobResponse m;
  m.mutable_event()->set_seq(seq);
  m.mutable_event()->mutable_state()->set_state(state);
  m.mutable_event()->mutable_state()->set_reason(reason);
  return m;
}

std::size_t count_of(const std::vector<std::string>& lines, const std::string& what) {
  std::size_t n = 0;
  for (const auto& l : lines)
    if (l.find(what) != std::string::npos) ++n;
  return n;
}

// A job handed to Slurm is QUEUED outside chuted's queue (no position): the
// header says where it waits, and follows Slurm's reason.
TEST(WatchView, AJobWaitingInSlurmShowsSlurmsReasonInTheHeader) {
  Capture out;
  WatchView view(out.file(), false, true);
  auto m = snapshot(v1::Job::QUEUED);
  m.mutable_snapshot()->set_queue_position(0);
  m.mutable_snapshot()->set_eta_seconds(0);
  m.mutable_snapshot()->set_reason("waiting in Slurm: Priority (job 12)");
  view.on(m);
  EXPECT_EQ(screen_of(out.text()).front(), "job j0123456789 (tiny\\x1b[2J): QUEUED (waiting in Slurm: Priority (job 12))");
  v1::Job now = m.snapshot();
  now.set_reason("waiting in Slurm: Resources (job 12)");
  view.on_queue_place(now);
  EXPECT_EQ(screen_of(out.text()).front(), "job j0123456789 (tiny\\x1b[2J): QUEUED (waiting in Slurm: Resources (job 12))");
  view.on(state_event(5, v1::Job::RUNNING, "running (Slurm job 12)"));
  EXPECT_EQ(count_of(screen_of(out.text()), "tiny\\x1b[2J): RUNNING"), 1u) << out.text();
}

TEST(WatchView, OnATerminalTheHeaderFollowsTheStateAndAReconnectPrintsNothingTwice) {
  Capture out;
  WatchView view(out.file(), false, true);
  view.on(snapshot(v1::Job::QUEUED));
  auto screen = screen_of(out.text());
  ASSERT_FALSE(screen.empty());
  EXPECT_EQ(screen.front(), "job j0123456789 (tiny\\x1b[2J): QUEUED  #2 in the queue, starts in ~1:15");
  view.on(state_event(2, v1::Job::RUNNING, "running"));
  view.on_connection_lost("chuted is shutting down");
  screen = screen_of(out.text());
  EXPECT_EQ(count_of(screen, "RUNNING  [reconnecting"), 1u) << out.text();
  view.on(snapshot(v1::Job::RUNNING));
  view.on(state_event(3, v1::Job::SUCCEEDED, "finished"));
  view.finish();
  screen = screen_of(out.text());
  EXPECT_EQ(count_of(screen, "job j0123456789"), 1u) << out.text();
  EXPECT_EQ(count_of(screen, "reconnecting"), 0u) << out.text();
  EXPECT_EQ(count_of(screen, "[2] RUNNING: running"), 1u) << out.text();
  EXPECT_EQ(count_of(screen, "job j0123456789 (tiny\\x1b[2J): SUCCEEDED (finished)"), 1u) << out.text();
  for (const auto& l : screen) EXPECT_EQ(l.find('\x1b'), std::string::npos) << l;
}

// One renderer: `chute run` (the core's Progress) and `chute watch` (the
// daemon's JobProgress) say the same of the same progress.
TEST(ProgressText, RunAndWatchSayTheSameOfTheSameProgress) {
  Progress core;
  core.phase = Phase::kSample;
  core.step = 1200;
  core.total_steps = 5000;
  core.time = 0.12;
  core.steps_per_second = 8100;
  core.eta_seconds = 4;
  core.steady = true;
  v1::JobProgress wire;
  wire.set_phase("sample");
  wire.set_step(1200);
  wire.set_total_steps(5000);
  wire.set_time_tau(0.12);
  wire.set_steps_per_second(8100);
  wire.set_eta_seconds(4);
  wire.set_steady(true);
  const std::string line = "sample      1200/5000 steps ( 24%)  t = 0.12 tau  8.1k steps/s  ETA 0:04  steady";
  EXPECT_EQ(progress_text(wire), line);
  EXPECT_EQ(describe_progress(core), line);  // no contacts yet: nothing more
  EXPECT_EQ(progress_text(wire, false), "sample      1200/5000 steps ( 24%)  t = 0.12 tau  8.1k steps/s  steady");
  EXPECT_EQ(terminal_line(figures_of(core), 200), terminal_line(figures_of(wire), 200));
  EXPECT_EQ(format_rate(812), "812");
  EXPECT_EQ(format_rate(1.26e6), "1.3M");
  // A daemon's phase is escaped before it reaches the terminal.
  wire.set_phase("\x1b[2Jsample");
  EXPECT_EQ(progress_text(wire).find('\x1b'), std::string::npos) << progress_text(wire);
}

}  // namespace
}  // namespace chute::cli
