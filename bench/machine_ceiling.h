// What this machine gives a second thread at best: the speed-up of work
// that shares nothing (a compute loop per thread, no memory traffic, no
// synchronisation), measured beside chute's own runs so that a thread
// scaling figure can be read against the host's ceiling rather than
// against the ideal (on a shared virtual machine the vCPUs are not
// always all ours).
#pragma once

#include <vector>

namespace chute::bench {

struct Ceiling {
  std::vector<double> ratios;  // per round: threads * (1-thread time) / (all-threads time)
  double median = 0.0, lo = 0.0, hi = 0.0;
};

// Median and range of per-round ratios (not empty).
Ceiling summarize(std::vector<double> ratios);

// `rounds` rounds of about `seconds` each, 1 thread and `threads` threads in
// turn (order reversed every round); every thread runs the same loop.
Ceiling measure_ceiling(int threads, int rounds = 5, double seconds = 0.25);

}  // namespace chute::bench
