// A sweep as `chute ls --sweep`, `status`, `watch` and `cancel` show it:
// the commands dispatch here when given a sweep id ("sw-..."). Every
// string from the daemon goes through printable().
#pragma once

#include <string>

#include "client/remote.h"

namespace chute::cli {

// Sweep ids start "sw-"; job ids never do.
bool is_sweep_id(const std::string& id);

// GetSweep.
grpc::Status get_sweep(Remote& remote, const std::string& id, v1::Sweep& sweep);

// "16 jobs: 5 done, 2 running, 8 queued, 1 failed, 0 cancelled"
std::string sweep_summary(const v1::Sweep& sweep);
// "quick: angle_deg=22,24 x kn_mg_per_d=1e5,2e5 (4 jobs)"
std::string sweep_grid_text(const v1::Sweep& sweep);
// One job of a sweep on one line: id, state, progress or reason, ETA, name.
std::string sweep_job_line(const v1::Job& job);

// The commands' sweep forms; each returns the exit status.
int sweep_status(Remote& remote, const std::string& id);
int sweep_watch(Remote& remote, const std::string& id, double poll_seconds = 1.0);
int sweep_cancel(Remote& remote, const std::string& id);
// `chute ls` with no sweep id lists the sweeps themselves when asked
// (--sweeps).
int list_sweeps(Remote& remote, const std::string& owner);

// A JSON string literal ("..." with escapes).
std::string json_string(const std::string& text);

}  // namespace chute::cli
