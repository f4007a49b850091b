// Whose job runs next when a worker is free: owners with queued jobs take
// turns in the order of their names, starting after the owner served
// last, so that one owner's 200-job sweep does not starve another's single
// job. An owner already running --max-running-per-user jobs is passed over.
// (Within an owner's queue, priority then age decide: JobStore::next_queued_of.)
#pragma once

#include <map>
#include <optional>
#include <string>

namespace chute::server {

// `queued` and `running`: jobs by owner. `max_running` 0: no limit.
std::optional<std::string> next_owner(const std::map<std::string, int>& queued,
                                      const std::map<std::string, int>& running,
                                      const std::string& last_served, int max_running);

}  // namespace chute::server
