// Running a real program from a test (no shell, so no quoting), with its
// stdout and stderr captured and its exit status decoded.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

#include "tests/temp_dir.h"

namespace chute::test_support {

struct ProcessResult {
  int exit_status = -1;  // when it exited
  int signal = 0;        // when a signal ended it
  bool timed_out = false;
  std::string out, err;
};

class ChildProcess {
 public:
  // Starts argv[0] (a path) with stdin from /dev/null.
  explicit ChildProcess(const std::vector<std::string>& argv);
  ~ChildProcess();  // kills it if still running
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  void send_signal(int sig);
  // What it has written to stderr so far (while it runs).
  std::string stderr_so_far() const;
  std::string stdout_so_far() const;
  // Waits for it to end; after `timeout_seconds` kills it (timed_out).
  ProcessResult wait(double timeout_seconds = 120.0);

 private:
  TempDir capture_;
  pid_t pid_ = -1;
};

// Runs to completion.
ProcessResult run_process(const std::vector<std::string>& argv, double timeout_seconds = 120.0);

// The lines of `text` (a final newline ends the last line, it does not
// start an empty one).
std::vector<std::string> lines_of(const std::string& text);

}  // namespace chute::test_support
