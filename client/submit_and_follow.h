// Submitting specs and, with --wait or --watch, following them to the end:
// what `chute submit` and `chute sweep` share.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "chute/v1/job_spec.pb.h"
#include "client/remote.h"
#include "client/spec_file.h"

namespace chute::cli {

struct SubmitFlags {
  bool wait = false;   // exit 0 only if every job SUCCEEDED
  bool watch = false;  // the live view of each job in turn
  std::string owner;   // "" (default): the user chuted knows the token as; else admins only
  int priority = 0;    // within the owner's own queue: higher runs first
};

// --priority N, for submit and sweep. Throws UsageError.
int parse_priority(const std::string& text);

// A fresh request_id (host, process and random bits): a retry with the
// same one never makes two jobs.
std::string new_request_id();

// The upload of a spec's initial state.
v1::DataFile data_file(const InitialState& state);

// Submits every spec, all or none (SubmitJobs; one spec alone goes by
// SubmitJob), with fresh request_ids (retried once after a deadline with
// the same ones), prints the job ids (or JSON), then follows them as the
// flags say. A refusal names the file (SpecFile::path) of the spec it is
// about. Returns the exit status.
int submit_and_follow(Remote& remote, const std::vector<SpecFile>& specs, const SubmitFlags& flags);

// Follows the jobs as --wait/--watch say; returns the exit status.
int follow_jobs(Remote& remote, const std::vector<std::string>& ids, const SubmitFlags& flags);

}  // namespace chute::cli
