// A persistent team of threads for the stepping loop: the calling thread
// and size() - 1 workers run one function together, with barriers inside
// it. A waiting thread spins for a while and then sleeps in the kernel
// (futex), so that a team sharing its cores with other busy processes
// hands the core over instead of spinning through a time slice (an OpenMP
// team spinning at every barrier in that situation ran 25-40x slower).
// How long it spins adapts to the waits it sees: long enough to cover the
// short ones (the partner is running and nearly there: sleeping would add
// a wake-up), shorter after long ones (the partner is not running). Work
// is shared through WorkQueues, and a worker that has not joined a job by
// the time the calling thread is done with its share is left out of it
// (see run()): a worker that is not running holds nobody up. A member that
// throws (out of memory, say) ends the job for everybody: the others stop
// waiting for it, and run() rethrows on the calling thread once every
// member has returned, so a failed step fails its run, not the process.
#pragma once

#include <atomic>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace chute {

// Chunks of work [0, chunks) dealt to the threads of a team: each thread
// starts with its own consecutive share (the caller's guess at equal work)
// and takes from the front of it; a thread that runs out takes from the
// back of another's share. A thread that starts late, or is slowed by
// other work on its core, is thus covered for by the others instead of
// holding them at the next barrier, and each thread keeps to its own
// particles while all goes well. Which thread ran a chunk must not
// matter to the result.
class WorkQueue {
 public:
  // Shares for `threads` threads: thread t owns [first[t], first[t + 1]),
  // first[threads] = chunks. Call before the team runs.
  void deal(const int* first, int threads);
  // Equal shares of `chunks` for `threads` threads.
  void deal_evenly(int chunks, int threads);
  // The next chunk for thread t, or -1 when none is left anywhere.
  int next(int t);

 private:
  // What is left of a share, [front, back), in one word, so that the owner
  // taking from the front and a thief from the back never both get the
  // last chunk.
  struct alignas(64) Share {
    std::atomic<std::uint64_t> word{0};
  };
  static std::uint64_t pack(int front, int back) {
    return static_cast<std::uint64_t>(static_cast<std::uint32_t>(front)) << 32 |
           static_cast<std::uint32_t>(back);
  }
  int take(int share, bool from_front);

  std::unique_ptr<Share[]> shares_;
  int threads_ = 0, capacity_ = 0;
};

class ThreadTeam {
 public:
  // threads >= 1; threads - 1 workers are started (none for 1).
  explicit ThreadTeam(int threads);
  ~ThreadTeam();
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;

  int size() const { return size_; }

  // Runs fn(t) on the calling thread (t = 0) and on each worker t that
  // joins in time, and returns once all that joined have returned. A worker
  // joins unless the job has closed: at the first barrier() or when the
  // calling thread's fn(0) returns, whichever comes first. So a worker that
  // is not running (its core taken by other work) holds nobody up; fn must
  // therefore share its work through a WorkQueue (or run_chunks()), never
  // by a fixed share per t. Not reentrant. If fn throws on any member, the
  // first exception is rethrown here after all members have returned;
  // what the job was computing is then incomplete (not every chunk need
  // have run) and must be discarded.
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

  // Runs fn(c) for every c in [0, chunks), the chunks dealt evenly to the
  // threads and rebalanced by a WorkQueue. Not reentrant.
  template <class Fn>
  void run_chunks(int chunks, Fn&& fn) {
    if (size_ == 1) {
      for (int c = 0; c < chunks; ++c) fn(c);
      return;
    }
    chunks_.deal_evenly(chunks, size_);
    run([&](int t) {
      for (int c; (c = chunks_.next(t)) >= 0;) fn(c);
    });
  }
  // How many chunks to cut `items` into for `threads` threads: enough that
  // a late thread's share can be taken over a piece at a time, few enough
  // that the per-chunk costs (the pair loop's halos) stay small; the same
  // for every count up to 4 threads, so that the pair loop's sums, which
  // depend on it, agree to the bit for 2, 3 and 4 threads.
  static int chunks_for(int threads, std::size_t items);

  // Inside run(): returns once every thread that joined the job has called
  // it (and closes the job to latecomers), or at once when a member has
  // failed (threw): the job is then void.
  void barrier();

  // Inside run(): whether a member of the current job has thrown. A member
  // waiting for another's work (spin_until) must stop when it turns true,
  // since that work may never come.
  bool failed() const { return failed_.load(); }

  static constexpr int kMinSpinUs = 10, kMaxSpinUs = 400;

  // Inside run(): waits until done() holds, for a condition that a running
  // member of the job is about to make true (spins, yielding the core now
  // and then in case that member is not running). Unlike wait_change() it
  // never sleeps in the kernel, so the thread that makes done() true need
  // not notify (the pair loop's per-block flags: no syscall per block).
  template <class Done>
  static void spin_until(Done&& done) {
    for (int k = 0; !done(); ++k) {
      if (k % 64 == 63) {
        std::this_thread::yield();
      } else {
        cpu_relax();
      }
    }
  }

 private:
  static void cpu_relax();
  using Call = void (*)(void*, int);
  void dispatch(Call call, void* fn);
  // Runs one member's share; an exception is kept for run() and fails the job.
  void member(Call call, void* fn, int t) noexcept;
  void worker(int t);
  // Closes the current job to workers not yet in it; returns how many are.
  std::uint32_t close_job();
  // The job word: generation (high 32 bits), closed flag (bit 31), workers
  // in the job (low 31 bits).
  static constexpr std::uint64_t kClosed = 1u << 31;
  static std::uint64_t job_gen(std::uint64_t w) { return w >> 32; }
  static std::uint32_t job_count(std::uint64_t w) { return static_cast<std::uint32_t>(w & (kClosed - 1)); }
  // Waits until word != old: spins, then sleeps.
  void wait_change(const std::atomic<std::uint32_t>& word, std::uint32_t old);

  int size_;
  // Each thread's current spin, microseconds (own cache line each).
  struct alignas(64) Spin {
    int us = 100;
  };
  std::vector<Spin> spin_;
  std::vector<std::thread> workers_;
  WorkQueue chunks_;
  Call call_ = nullptr;
  void* fn_ = nullptr;
  // Atomic: a worker that woke too late for the last job may be reading it
  // while the destructor sets it.
  std::atomic<bool> quit_{false};
  alignas(64) std::atomic<std::uint32_t> start_gen_{0};   // bumped to start a job
  alignas(64) std::atomic<std::uint64_t> job_{0};         // see job_gen()
  alignas(64) std::atomic<std::uint32_t> finished_{0};    // workers done with the job
  alignas(64) std::atomic<std::uint32_t> arrived_{0};     // at the barrier
  alignas(64) std::atomic<std::uint32_t> barrier_gen_{0};
  // A member threw in the current job (seq_cst: see barrier()); the first
  // exception, under error_mutex_.
  alignas(64) std::atomic<bool> failed_{false};
  std::mutex error_mutex_;
  std::exception_ptr error_;
};

}  // namespace chute
