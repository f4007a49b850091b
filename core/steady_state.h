// Steady state as docs/model.md defines it: time-independent kinetic energy. The
// kinetic-energy samples are grouped into consecutive windows; the flow is
// steady once the means of the last `windows` windows all lie within the
// tolerance (relative to the smallest) of each other. The plainest
// reading, the last window against the one before, is windows = 2.
//
// Why more than two, and why all of them against each other rather than
// each against the one before: a flow relaxing towards steady state with
// time constant T changes by about (its distance from steady) x window / T
// per window, so a neighbouring-window test passes it while it is still
// tolerance x T / window away (the 37 d chutes relax with T = 150-340
// tau: with 25 tau windows and 2% they passed 10-13% below their steady
// speed, and tests of each pair let that creep add up over the pairs).
// Over a span of n windows the distance it accepts is (n - 1) times
// smaller; and one pair passing by chance amid change is not enough (seen
// at kn = 2e3: 'steady' at 40 tau, still speeding up at 75).
#pragma once

#include <cstdint>
#include <vector>

namespace chute {

class SteadyStateDetector {
 public:
  SteadyStateDetector(std::int64_t samples_per_window, double tolerance, int windows = 4)
      : window_(samples_per_window < 1 ? 1 : samples_per_window), tol_(tolerance),
        windows_(windows < 2 ? 2 : static_cast<std::size_t>(windows)) {}

  // Returns true when this sample completed the window that made it steady
  // (once; later samples keep steady() true).
  bool add(double time, double kinetic_energy);
  bool steady() const { return steady_; }
  double steady_time() const { return steady_time_; }  // when it became steady
  double last_change() const { return last_change_; }  // relative change of the last two windows

  // State, for checkpoints.
  struct State {
    std::int64_t in_window = 0;
    double sum = 0.0, steady_time = -1.0, last_change = -1.0;
    bool steady = false;
    std::vector<double> recent;  // means of the last completed windows, oldest first
  };
  State state() const { return {n_, sum_, steady_time_, last_change_, steady_, recent_}; }
  void restore(const State& s);

 private:
  std::int64_t window_;
  double tol_;
  std::size_t windows_;
  std::int64_t n_ = 0;
  double sum_ = 0.0;
  std::vector<double> recent_;  // at most windows_
  double steady_time_ = -1.0, last_change_ = -1.0;
  bool steady_ = false;
};

}  // namespace chute
