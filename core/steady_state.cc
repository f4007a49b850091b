#include "core/steady_state.h"

#include <cmath>

namespace chute {

bool SteadyStateDetector::add(double time, double kinetic_energy) {
  sum_ += kinetic_energy;
  if (++n_ < window_) return false;
  const double mean = sum_ / static_cast<double>(n_);
  n_ = 0;
  sum_ = 0.0;
  bool became = false;
  if (prev_ > 0.0) {
    last_change_ = std::abs(mean - prev_) / prev_;
    passes_ = last_change_ < tol_ ? passes_ + 1 : 0;
    if (!steady_ && passes_ >= passes_needed_) {
      steady_ = true;
      steady_time_ = time;
      became = true;
    }
  }
  prev_ = mean;
  return became;
}

}  // namespace chute
