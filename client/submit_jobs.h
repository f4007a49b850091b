// Submitting specs and, with --wait or --watch, following them to the end:
// what `chute submit` and `chute sweep` share.
#pragma once

#include <string>
#include <vector>

#include "chute/v1/job_spec.pb.h"
#include "client/remote.h"

namespace chute::cli {

struct SubmitFlags {
  bool wait = false;   // exit 0 only if every job SUCCEEDED
  bool watch = false;  // the live view of each job in turn
  std::string owner;   // "" (default): the user chuted knows the token as; else admins only
  int priority = 0;    // within the owner's own queue: higher runs first
};

// --priority N, for submit and sweep. Throws UsageError.
int parse_priority(const std::string& text);

// A spec file read and parsed here, so that a bad file is reported before
// anything is sent; a relative geometry.initial_state_lammps_data is made
// absolute. Throws std::runtime_error (the message names the file).
v1::JobSpec read_spec_file(const std::string& path);

// Submits each spec with a fresh request_id (retried once after a deadline
// with the same one, so a retry never makes two jobs), prints the job ids
// (or JSON), then follows them as the flags say. Returns the exit status.
int submit_and_follow(Remote& remote, const std::vector<v1::JobSpec>& specs, const SubmitFlags& flags);

}  // namespace chute::cli
