#include "server/run_job_dir.h"

#include <signal.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "server/event_file.h"
#include "server/job_dir_lock.h"
#include "server/job_runner.h"

namespace chute::server {

namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_stop_signal(int) { g_stop = true; }

// Live statistics are not written: chuted rebuilds them from the events.
class FileSink : public JobSink {
 public:
  explicit FileSink(EventFileWriter& file) : file_(file) {}
  void append(v1::JobEvent event) override { file_.append(std::move(event)); }
  void set_live(const v1::LiveStats&) override {}

 private:
  EventFileWriter& file_;
};

}  // namespace

int run_job_dir(const Options& options) {
  const fs::path dir = fs::absolute(options.run_job_dir);
  std::unique_ptr<JobDirLock> lock;
  try {
    lock = std::make_unique<JobDirLock>(dir);
  } catch (const JobDirBusy& e) {
    std::fprintf(stderr, "chuted --run-job: %s; this copy exits and leaves it alone\n", e.what());
    return kRunJobBusyExit;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "chuted --run-job: %s\n", e.what());
    return 1;
  }
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);

  // A copy that Slurm starts again after the job ended (a requeue after a
  // controller crash) must not overwrite its results.
  if (read_run_outcome(dir).kind == "finished" && fs::exists(dir / job::kResultsFile)) {
    std::fprintf(stderr, "chuted --run-job: %s has finished already; this copy leaves it alone\n", dir.c_str());
    return 0;
  }
  std::error_code ignored;
  fs::remove(dir / job::kRunOutcomeFile, ignored);  // an earlier, unfinished run's
  std::string spec_json;
  {
    std::ifstream in(dir / job::kSpecFile, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    spec_json = s.str();
    if (!in || spec_json.empty()) {
      std::fprintf(stderr, "chuted --run-job: %s: cannot read\n", (dir / job::kSpecFile).c_str());
      write_run_outcome(dir, "failed", "the node cannot read " + (dir / job::kSpecFile).string());
      return 1;
    }
  }
  JobOutcome out;
  try {
    EventFileWriter events(dir);
    FileSink sink(events);
    const std::string job_id = dir.filename().string();
    out = run_job(job_id, dir, spec_json, options, g_stop, sink);
  } catch (const std::exception& e) {
    out.failed = true;
    out.reason = e.what();
  }
  const char* kind = out.failed ? "failed" : out.stopped ? "stopped" : "finished";
  try {
    write_run_outcome(dir, kind, out.reason);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "chuted --run-job: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "chuted --run-job: %s: %s (%s)\n", dir.c_str(), kind, out.reason.c_str());
  return out.failed ? 1 : out.stopped ? 3 : 0;
}

}  // namespace chute::server
