// The thread team's contract: every chunk of every job is done exactly
// once, work before a barrier is finished before any work after it, and a
// job completes whether or not its workers are running. Eight threads on
// this machine's two cores are mostly not running, so workers join late,
// or not at all, all the time.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/thread_team.h"

namespace chute {
namespace {

TEST(ThreadTeam, EveryChunkOnceWhetherWorkersJoinOrNot) {
  for (const int threads : {2, 3, 8}) {
    ThreadTeam team(threads);
    constexpr int kChunks = 37;
    std::vector<int> done(kChunks);
    for (int job = 0; job < 3000; ++job) {
      std::fill(done.begin(), done.end(), 0);
      team.run_chunks(kChunks, [&](int c) { ++done[static_cast<std::size_t>(c)]; });
      for (int c = 0; c < kChunks; ++c) ASSERT_EQ(done[static_cast<std::size_t>(c)], 1) << threads << " " << job << " " << c;
    }
  }
}

TEST(ThreadTeam, WorkAfterABarrierSeesAllTheWorkBeforeIt) {
  for (const int threads : {2, 3, 8}) {
    ThreadTeam team(threads);
    constexpr int kChunks = 24;
    WorkQueue before, after;
    std::vector<long> a(kChunks), b(kChunks);
    std::atomic<int> joined_runs{0};
    for (int job = 0; job < 3000; ++job) {
      before.deal_evenly(kChunks, threads);
      after.deal_evenly(kChunks, threads);
      team.run([&](int t) {
        if (t > 0) joined_runs.fetch_add(1, std::memory_order_relaxed);
        for (int c; (c = before.next(t)) >= 0;) a[static_cast<std::size_t>(c)] = job * 100 + c;
        team.barrier();
        // Every chunk reads what two others wrote before the barrier.
        for (int c; (c = after.next(t)) >= 0;)
          b[static_cast<std::size_t>(c)] =
              a[static_cast<std::size_t>((c + 1) % kChunks)] + a[static_cast<std::size_t>((c + 7) % kChunks)];
      });
      for (int c = 0; c < kChunks; ++c)
        ASSERT_EQ(b[static_cast<std::size_t>(c)], 2L * job * 100 + (c + 1) % kChunks + (c + 7) % kChunks)
            << threads << " " << job << " " << c;
    }
    std::printf("%d threads: workers joined %d of %d possible times\n", threads, joined_runs.load(),
                3000 * (threads - 1));
  }
}

// A chunk that throws, on whichever thread takes it (the caller's first
// chunk, a worker's, a stolen one): run_chunks rethrows it on the caller
// once every member is out, and the next job runs every chunk once.
TEST(ThreadTeam, AThrowingChunkIsRethrownAndTheTeamGoesOn) {
  const std::thread::id caller = std::this_thread::get_id();
  for (const int threads : {2, 3, 8}) {
    ThreadTeam team(threads);
    constexpr int kChunks = 37;
    std::vector<int> done(kChunks);
    std::atomic<int> on_workers{0};
    for (int job = 0; job < 300; ++job) {
      const int bad = job % kChunks;
      try {
        team.run_chunks(kChunks, [&](int c) {
          // Long enough for the workers to join: the throw lands on them too.
          const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(20);
          while (std::chrono::steady_clock::now() < until) {
          }
          if (c == bad) {
            on_workers += std::this_thread::get_id() != caller;
            throw std::runtime_error("chunk " + std::to_string(c));
          }
        });
        ADD_FAILURE() << "no exception, " << threads << " threads, job " << job;
      } catch (const std::runtime_error& e) {
        ASSERT_EQ(std::string(e.what()), "chunk " + std::to_string(bad));
      }
      std::fill(done.begin(), done.end(), 0);
      team.run_chunks(kChunks, [&](int c) { ++done[static_cast<std::size_t>(c)]; });
      for (int c = 0; c < kChunks; ++c) ASSERT_EQ(done[static_cast<std::size_t>(c)], 1) << threads << " " << job << " " << c;
    }
    EXPECT_GT(on_workers.load(), 0) << threads << " threads: every throw was the caller's";
  }
}

// A member that throws before a barrier leaves nobody waiting there for it.
TEST(ThreadTeam, AMemberThatThrowsHoldsNobodyAtABarrier) {
  for (const int threads : {2, 3, 8}) {
    ThreadTeam team(threads);
    constexpr int kChunks = 24;
    WorkQueue before;
    for (int job = 0; job < 1000; ++job) {
      before.deal_evenly(kChunks, threads);
      const int bad = (job * 7) % kChunks;
      bool thrown = false;
      try {
        team.run([&](int t) {
          for (int c; (c = before.next(t)) >= 0;)
            if (c == bad) throw std::runtime_error("before the barrier");
          team.barrier();
          team.barrier();
        });
      } catch (const std::runtime_error&) {
        thrown = true;
      }
      ASSERT_TRUE(thrown) << threads << " threads, job " << job;
    }
  }
}

TEST(WorkQueue, OwnersTakeFromTheFrontThievesFromTheBack) {
  WorkQueue q;
  const int first[] = {0, 3, 5};
  q.deal(first, 2);
  EXPECT_EQ(q.next(0), 0);
  EXPECT_EQ(q.next(1), 3);
  EXPECT_EQ(q.next(1), 4);
  EXPECT_EQ(q.next(1), 2);  // its own are gone: the back of thread 0's
  EXPECT_EQ(q.next(0), 1);
  EXPECT_EQ(q.next(0), -1);
  EXPECT_EQ(q.next(1), -1);
}

}  // namespace
}  // namespace chute
