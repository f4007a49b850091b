// Steady state as MODEL.md defines it: time-independent kinetic energy. The
// kinetic-energy samples are grouped into consecutive windows; the flow is
// steady once `passes` consecutive windows each differ from the one before
// by less than the tolerance (relative). One passing pair is not enough: a
// flow still accelerating slowly out of its start-up transient can pass once
// by chance (seen at kn = 2e3: 'steady' at 40 tau, still speeding up at 75).
#pragma once

#include <cstdint>

namespace chute {

class SteadyStateDetector {
 public:
  SteadyStateDetector(std::int64_t samples_per_window, double tolerance, int passes = 3)
      : window_(samples_per_window < 1 ? 1 : samples_per_window), tol_(tolerance),
        passes_needed_(passes < 1 ? 1 : passes) {}

  // Returns true when this sample completed the window that made it steady
  // (once; later samples keep steady() true).
  bool add(double time, double kinetic_energy);
  bool steady() const { return steady_; }
  double steady_time() const { return steady_time_; }  // when it became steady
  double last_change() const { return last_change_; }  // relative change of the last two windows

  // State, for checkpoints.
  struct State {
    std::int64_t in_window = 0;
    double sum = 0.0, previous_mean = -1.0, steady_time = -1.0, last_change = -1.0;
    bool steady = false;
    std::int64_t passes = 0;
  };
  State state() const { return {n_, sum_, prev_, steady_time_, last_change_, steady_, passes_}; }
  void restore(const State& s) {
    n_ = s.in_window; sum_ = s.sum; prev_ = s.previous_mean; steady_time_ = s.steady_time;
    last_change_ = s.last_change; steady_ = s.steady; passes_ = s.passes;
  }

 private:
  std::int64_t window_;
  double tol_;
  int passes_needed_;
  std::int64_t passes_ = 0;  // consecutive passing window pairs
  std::int64_t n_ = 0;
  double sum_ = 0.0, prev_ = -1.0;
  double steady_time_ = -1.0, last_change_ = -1.0;
  bool steady_ = false;
};

}  // namespace chute
