#include "core/thread_team.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace chute {

namespace {
// The calling thread's index in the team it is running for.
thread_local int tl_index = 0;

}  // namespace

void ThreadTeam::cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#else
  std::this_thread::yield();
#endif
}

ThreadTeam::ThreadTeam(int threads) : size_(threads) {
  if (threads < 1) throw std::invalid_argument("ThreadTeam: threads must be >= 1");
  spin_.resize(static_cast<std::size_t>(threads));
  workers_.reserve(static_cast<std::size_t>(threads - 1));
  for (int t = 1; t < threads; ++t) workers_.emplace_back([this, t] { worker(t); });
}

ThreadTeam::~ThreadTeam() {
  if (workers_.empty()) return;
  quit_.store(true, std::memory_order_relaxed);  // published by the release below
  start_gen_.fetch_add(1, std::memory_order_release);
  start_gen_.notify_all();
  for (std::thread& w : workers_) w.join();
}

void ThreadTeam::wait_change(const std::atomic<std::uint32_t>& word, std::uint32_t old) {
  using Clock = std::chrono::steady_clock;
  int& spin_us = spin_[static_cast<std::size_t>(tl_index)].us;
  // Check the clock only every few dozen pauses: reading it costs more.
  const auto start = Clock::now();
  const auto deadline = start + std::chrono::microseconds(spin_us);
  for (;;) {
    for (int k = 0; k < 32; ++k) {
      if (word.load(std::memory_order_acquire) != old) return;
      cpu_relax();
    }
    if (Clock::now() >= deadline) break;
  }
  while (word.load(std::memory_order_acquire) == old) word.wait(old, std::memory_order_acquire);
  // Slept: a wait a little longer than the spin is covered next time; a
  // long one (the partner was not running, or a serial stretch) halves it.
  const double waited_us = std::chrono::duration<double, std::micro>(Clock::now() - start).count();
  spin_us = waited_us < kMaxSpinUs ? std::min(kMaxSpinUs, static_cast<int>(2.0 * waited_us) + 1)
                                   : std::max(kMinSpinUs, spin_us / 2);
}

void ThreadTeam::member(Call call, void* fn, int t) noexcept {
  try {
    call(fn, t);
  } catch (...) {
    {
      const std::lock_guard<std::mutex> lock(error_mutex_);
      if (!error_) error_ = std::current_exception();
    }
    failed_.store(true);
    // Wakes the members waiting at a barrier that this one will never reach.
    barrier_gen_.fetch_add(1);
    barrier_gen_.notify_all();
  }
}

void ThreadTeam::dispatch(Call call, void* fn) {
  tl_index = 0;
  call_ = call;
  fn_ = fn;
  failed_.store(false, std::memory_order_relaxed);  // published with the job below
  arrived_.store(0, std::memory_order_relaxed);
  const std::uint32_t gen = start_gen_.load(std::memory_order_relaxed) + 1;
  finished_.store(0, std::memory_order_relaxed);
  // Released by the stores below: a worker that sees the new generation
  // sees the job, and call_ and fn_ with it.
  job_.store(static_cast<std::uint64_t>(gen) << 32, std::memory_order_release);
  start_gen_.store(gen, std::memory_order_release);
  start_gen_.notify_all();
  member(call, fn, 0);
  const std::uint32_t joined = close_job();
  // Every member must be out of fn before it goes, thrown or not.
  for (std::uint32_t f; (f = finished_.load(std::memory_order_acquire)) != joined;) wait_change(finished_, f);
  if (failed_.load(std::memory_order_acquire)) {
    std::exception_ptr e;
    {
      const std::lock_guard<std::mutex> lock(error_mutex_);
      e = std::move(error_);
      error_ = nullptr;
    }
    std::rethrow_exception(e);
  }
}

std::uint32_t ThreadTeam::close_job() {
  std::uint64_t w = job_.load(std::memory_order_acquire);
  while (!(w & kClosed) && !job_.compare_exchange_weak(w, w | kClosed, std::memory_order_acq_rel)) {
  }
  return job_count(w);
}

void ThreadTeam::worker(int t) {
  tl_index = t;
  std::uint32_t seen = 0;
  for (;;) {
    wait_change(start_gen_, seen);
    seen = start_gen_.load(std::memory_order_acquire);
    if (quit_.load(std::memory_order_acquire)) return;
    // Join the job of generation `seen` if it is still open (a worker that
    // woke too late finds it closed, or a later job: it waits for the next).
    std::uint64_t w = job_.load(std::memory_order_acquire);
    bool joined = false;
    while (job_gen(w) == seen && !(w & kClosed))
      if (job_.compare_exchange_weak(w, w + 1, std::memory_order_acq_rel)) {
        joined = true;
        break;
      }
    if (!joined) continue;
    member(call_, fn_, t);
    finished_.fetch_add(1, std::memory_order_acq_rel);
    finished_.notify_all();
  }
}

void ThreadTeam::barrier() {
  if (size_ == 1) return;
  const std::uint32_t members = close_job() + 1;  // the workers in the job and the caller of run()
  const std::uint32_t gen = barrier_gen_.load();
  // A member that fails sets failed_ and then bumps barrier_gen_ (both
  // seq_cst): either the bump comes after the load above and the wait
  // below ends, or the flag is seen here. So nobody waits for it forever.
  if (failed_.load()) return;
  if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == members) {
    arrived_.store(0, std::memory_order_relaxed);
    barrier_gen_.fetch_add(1, std::memory_order_release);
    barrier_gen_.notify_all();
    return;
  }
  wait_change(barrier_gen_, gen);
}

int ThreadTeam::chunks_for(int threads, std::size_t items) {
  const std::size_t c = std::max<std::size_t>(16, 4 * static_cast<std::size_t>(threads));
  return static_cast<int>(std::max<std::size_t>(1, std::min(c, items)));
}

void WorkQueue::deal(const int* first, int threads) {
  if (threads > capacity_) {
    shares_ = std::make_unique<Share[]>(static_cast<std::size_t>(threads));
    capacity_ = threads;
  }
  threads_ = threads;
  for (int t = 0; t < threads; ++t) shares_[t].word.store(pack(first[t], first[t + 1]), std::memory_order_relaxed);
}

void WorkQueue::deal_evenly(int chunks, int threads) {
  std::vector<int> first(static_cast<std::size_t>(threads) + 1);
  for (int t = 0; t <= threads; ++t)
    first[static_cast<std::size_t>(t)] =
        static_cast<int>(static_cast<std::int64_t>(chunks) * t / threads);
  deal(first.data(), threads);
}

int WorkQueue::take(int share, bool from_front) {
  std::atomic<std::uint64_t>& word = shares_[share].word;
  std::uint64_t w = word.load(std::memory_order_relaxed);
  for (;;) {
    const int front = static_cast<int>(w >> 32), back = static_cast<int>(w & 0xffffffffu);
    if (front >= back) return -1;
    const std::uint64_t left = from_front ? pack(front + 1, back) : pack(front, back - 1);
    // Relaxed: the team's run() and barrier() order the chunks' data.
    if (word.compare_exchange_weak(w, left, std::memory_order_relaxed)) return from_front ? front : back - 1;
  }
}

int WorkQueue::next(int t) {
  if (const int c = take(t, true); c >= 0) return c;
  for (int k = 1; k < threads_; ++k)
    if (const int c = take((t + k) % threads_, false); c >= 0) return c;
  return -1;
}

}  // namespace chute
