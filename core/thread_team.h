// A persistent team of threads for the stepping loop: the calling thread
// and size() - 1 workers run one function together, with barriers inside
// it. A waiting thread spins for a while and then sleeps in the kernel
// (futex), so that a team sharing its cores with other busy processes
// hands the core over instead of spinning through a time slice (an OpenMP
// team spinning at every barrier in that situation ran 25-40x slower).
// How long it spins adapts to the waits it sees: long enough to cover the
// short ones (the partner is running and nearly there: sleeping would add
// a wake-up), shorter after long ones (the partner is not running).
#pragma once

#include <atomic>
#include <cstdint>
#include <thread>
#include <type_traits>
#include <vector>

namespace chute {

class ThreadTeam {
 public:
  // threads >= 1; threads - 1 workers are started (none for 1).
  explicit ThreadTeam(int threads);
  ~ThreadTeam();
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;

  int size() const { return size_; }

  // Runs fn(t) for every t in [0, size()), t = 0 on the calling thread, and
  // returns once all have returned. Not reentrant. fn must not throw.
  template <class Fn>
  void run(Fn&& fn) {
    if (size_ == 1) {
      fn(0);
      return;
    }
    using F = std::remove_reference_t<Fn>;
    auto call = [](void* f, int t) { (*static_cast<F*>(f))(t); };
    dispatch(call, const_cast<void*>(static_cast<const void*>(&fn)));
  }

  // Inside run(): returns once every thread of the team has called it.
  void barrier();

  static constexpr int kMinSpinUs = 10, kMaxSpinUs = 400;

 private:
  using Call = void (*)(void*, int);
  void dispatch(Call call, void* fn);
  void worker(int t);
  // Waits until word != old: spins, then sleeps.
  void wait_change(const std::atomic<std::uint32_t>& word, std::uint32_t old);

  int size_;
  // Each thread's current spin, microseconds (own cache line each).
  struct alignas(64) Spin {
    int us = 100;
  };
  std::vector<Spin> spin_;
  std::vector<std::thread> workers_;
  Call call_ = nullptr;
  void* fn_ = nullptr;
  bool quit_ = false;
  alignas(64) std::atomic<std::uint32_t> start_gen_{0};   // bumped to start a job
  alignas(64) std::atomic<std::uint32_t> pending_{0};     // workers still in the job
  alignas(64) std::atomic<std::uint32_t> done_gen_{0};    // bumped when pending_ reaches 0
  alignas(64) std::atomic<std::uint32_t> arrived_{0};     // at the barrier
  alignas(64) std::atomic<std::uint32_t> barrier_gen_{0};
};

}  // namespace chute
