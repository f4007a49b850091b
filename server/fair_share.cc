#include "server/fair_share.h"

namespace chute::server {

std::optional<std::string> next_owner(const std::map<std::string, int>& queued,
                                      const std::map<std::string, int>& running,
                                      const std::string& last_served, int max_running) {
  auto eligible = [&](const std::string& owner, int count) {
    if (count <= 0) return false;
    if (max_running <= 0) return true;
    const auto r = running.find(owner);
    return r == running.end() || r->second < max_running;
  };
  // First the owners after the last one served, then from the start
  // (which ends with the last one served itself).
  for (auto it = queued.upper_bound(last_served); it != queued.end(); ++it)
    if (eligible(it->first, it->second)) return it->first;
  for (auto it = queued.begin(); it != queued.end() && it->first <= last_served; ++it)
    if (eligible(it->first, it->second)) return it->first;
  return std::nullopt;
}

}  // namespace chute::server
