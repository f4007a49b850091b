#include "core/steady_state.h"

#include <algorithm>
#include <cmath>

namespace chute {

bool SteadyStateDetector::add(double time, double kinetic_energy) {
  sum_ += kinetic_energy;
  if (++n_ < window_) return false;
  const double mean = sum_ / static_cast<double>(n_);
  n_ = 0;
  sum_ = 0.0;
  if (!recent_.empty() && recent_.back() > 0.0)
    last_change_ = std::abs(mean - recent_.back()) / recent_.back();
  recent_.push_back(mean);
  if (recent_.size() > windows_) recent_.erase(recent_.begin());
  if (steady_ || recent_.size() < windows_) return false;
  const auto [lo, hi] = std::minmax_element(recent_.begin(), recent_.end());
  if (!(*lo > 0.0) || !(*hi - *lo < tol_ * *lo)) return false;
  steady_ = true;
  steady_time_ = time;
  return true;
}

void SteadyStateDetector::restore(const State& s) {
  n_ = s.in_window;
  sum_ = s.sum;
  steady_time_ = s.steady_time;
  last_change_ = s.last_change;
  steady_ = s.steady;
  recent_ = s.recent;
  if (recent_.size() > windows_) recent_.erase(recent_.begin(), recent_.end() - static_cast<long>(windows_));
}

}  // namespace chute
