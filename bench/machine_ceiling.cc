#include "bench/machine_ceiling.h"

#include <algorithm>
#include <chrono>
#include <thread>
#include <utility>

namespace chute::bench {
namespace {

using Clock = std::chrono::steady_clock;

// Two dependent multiply-add chains: registers only. The result is kept so
// that the compiler cannot drop the loop.
double spin_compute(long iterations, double seed) {
  double a = seed, b = 1.0 - seed;
  for (long i = 0; i < iterations; ++i) {
    a = a * 0.9999999 + 1e-9;
    b = b * 1.0000001 - 1e-9;
  }
  return a + b;
}

double time_threads(int threads, long iterations) {
  std::vector<double> out(static_cast<std::size_t>(threads));
  const auto t0 = Clock::now();
  std::vector<std::thread> team;
  for (int t = 1; t < threads; ++t)
    team.emplace_back([&out, t, iterations] { out[static_cast<std::size_t>(t)] = spin_compute(iterations, 0.5); });
  out[0] = spin_compute(iterations, 0.5);
  for (std::thread& w : team) w.join();
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  volatile double sink = out[0];
  (void)sink;
  return s;
}

}  // namespace

Ceiling measure_ceiling(int threads, int rounds, double seconds) {
  Ceiling c;
  if (threads < 2 || rounds < 1) return c;
  // Size the loop to about `seconds` on one thread.
  long iterations = 1'000'000;
  for (double s; (s = time_threads(1, iterations)) < 0.05;) iterations *= 4;
  iterations = static_cast<long>(static_cast<double>(iterations) * seconds / std::max(1e-6, time_threads(1, iterations)));
  for (int r = 0; r < rounds; ++r) {
    double one, all;
    if (r % 2 == 0) {
      one = time_threads(1, iterations);
      all = time_threads(threads, iterations);
    } else {
      all = time_threads(threads, iterations);
      one = time_threads(1, iterations);
    }
    c.ratios.push_back(threads * one / all);
  }
  return summarize(std::move(c.ratios));
}

Ceiling summarize(std::vector<double> ratios) {
  Ceiling c;
  c.ratios = std::move(ratios);
  std::vector<double> sorted = c.ratios;
  std::sort(sorted.begin(), sorted.end());
  c.median = sorted[sorted.size() / 2];
  c.lo = sorted.front();
  c.hi = sorted.back();
  return c;
}

}  // namespace chute::bench
