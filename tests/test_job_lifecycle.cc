// The job state machine (server/job_lifecycle.h) on a real SQLite store
// and a real events directory: each transition of the table writes the
// store, exactly one state event and exactly one count; every other pair
// is refused and changes nothing; a lost race changes nothing; reconcile()
// repairs the gap a crash leaves between the store and the events.
#include <gtest/gtest.h>

#include <chrono>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "server/event_hub.h"
#include "server/job_lifecycle.h"
#include "server/job_store.h"
#include "server/metrics.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using test_support::TempDir;
using server::JobLifecycle;
using State = v1::Job::State;

const std::vector<State> kStates = {v1::Job::STATE_UNSPECIFIED, v1::Job::QUEUED,    v1::Job::RUNNING,
                                    v1::Job::SUCCEEDED,         v1::Job::FAILED,    v1::Job::CANCELLED};

struct Daemon {
  explicit Daemon(const TempDir& dir) : store((dir / "jobs.db").string()), hub(dir / "jobs"), life(store, hub, &metrics) {}
  server::JobStore store;
  server::EventHub hub;
  server::Metrics metrics;
  JobLifecycle life;

  std::uint64_t all_counts() const {
    std::uint64_t n = 0;
    for (auto from : kStates)
      for (auto to : kStates) n += metrics.transitions(from, to);
    return n;
  }
  std::vector<v1::JobEvent> events(const std::string& id) {
    return hub.read(id, 0, std::chrono::milliseconds(0)).events;
  }
  // A new job brought to `state` through the table.
  std::string job_in(State state, const std::string& request_id) {
    const std::string id = store.insert(request_id, "alice", "j", "{}", 100).job.id();
    life.submitted(id);
    if (state == v1::Job::QUEUED) return id;
    if (state == v1::Job::CANCELLED) {
      EXPECT_TRUE(life.transition(id, v1::Job::QUEUED, v1::Job::CANCELLED, "setup"));
      return id;
    }
    EXPECT_TRUE(life.transition(id, v1::Job::QUEUED, v1::Job::RUNNING, "setup"));
    if (state != v1::Job::RUNNING) {
      EXPECT_TRUE(life.transition(id, v1::Job::RUNNING, state, "setup"));
    }
    return id;
  }
};

TEST(JobLifecycle, SubmittedLogsOneQueuedEventAndCountsIt) {
  TempDir dir;
  Daemon d(dir);
  const std::string id = d.store.insert("r", "alice", "j", "{}", 10).job.id();
  d.life.submitted(id);
  const auto events = d.events(id);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].state().state(), v1::Job::QUEUED);
  EXPECT_EQ(d.metrics.transitions(v1::Job::STATE_UNSPECIFIED, v1::Job::QUEUED), 1u);
  EXPECT_EQ(d.all_counts(), 1u);
}

TEST(JobLifecycle, EachTransitionOfTheTableWritesTheStoreOneEventAndOneCount) {
  int n = 0;
  for (const auto& t : server::kJobTransitions) {
    if (t.from == v1::Job::STATE_UNSPECIFIED) continue;  // submitted(), above
    SCOPED_TRACE(server::state_name(t.from) + " -> " + server::state_name(t.to));
    TempDir dir;
    Daemon d(dir);
    const std::string id = d.job_in(t.from, "r" + std::to_string(n++));
    const auto events_before = d.events(id).size();
    const auto counts_before = d.all_counts();
    const auto this_before = d.metrics.transitions(t.from, t.to);
    ASSERT_TRUE(d.life.transition(id, t.from, t.to, "why"));
    const auto job = d.store.get(id, false);
    ASSERT_TRUE(job);
    EXPECT_EQ(job->state(), t.to);
    EXPECT_EQ(job->reason(), "why");
    const auto events = d.events(id);
    ASSERT_EQ(events.size(), events_before + 1);
    ASSERT_TRUE(events.back().has_state());
    EXPECT_EQ(events.back().state().state(), t.to);
    EXPECT_EQ(events.back().state().reason(), "why");
    EXPECT_EQ(d.hub.read(id, 0, std::chrono::milliseconds(0)).ended, is_terminal(t.to));
    EXPECT_EQ(d.metrics.transitions(t.from, t.to), this_before + 1);
    EXPECT_EQ(d.all_counts(), counts_before + 1);
    // Once only: the job is no longer in `from` (compare-and-set).
    EXPECT_FALSE(d.life.transition(id, t.from, t.to, "again"));
    EXPECT_EQ(d.events(id).size(), events.size());
    EXPECT_EQ(d.all_counts(), counts_before + 1);
  }
  EXPECT_EQ(n, static_cast<int>(std::size(server::kJobTransitions)) - 1);
}

TEST(JobLifecycle, EveryPairOutsideTheTableIsRefusedAndChangesNothing) {
  int refused = 0;
  for (auto from : kStates)
    for (auto to : kStates) {
      if (server::transition_allowed(from, to)) continue;
      SCOPED_TRACE(server::state_name(from) + " -> " + server::state_name(to));
      TempDir dir;
      Daemon d(dir);
      // A job really in `from` (or, for "not stored yet", a queued one).
      const std::string id = d.job_in(from == v1::Job::STATE_UNSPECIFIED ? v1::Job::QUEUED : from, "r");
      const auto before = d.store.get(id, false);
      const auto events_before = d.events(id).size();
      const auto counts_before = d.all_counts();
      EXPECT_THROW(d.life.transition(id, from, to, "illegal"), server::IllegalTransitionError);
      const auto after = d.store.get(id, false);
      ASSERT_TRUE(before && after);
      EXPECT_EQ(after->state(), before->state());
      EXPECT_EQ(after->reason(), before->reason());
      EXPECT_EQ(d.events(id).size(), events_before);
      EXPECT_EQ(d.all_counts(), counts_before);
      ++refused;
    }
  // 6 x 6 pairs, of which the table allows 9.
  EXPECT_EQ(refused, 36 - 9);
  EXPECT_FALSE(server::transition_allowed(v1::Job::SUCCEEDED, v1::Job::RUNNING));
  EXPECT_FALSE(server::transition_allowed(v1::Job::CANCELLED, v1::Job::QUEUED));
  EXPECT_FALSE(server::transition_allowed(v1::Job::QUEUED, v1::Job::SUCCEEDED));
}

// A job handed to Slurm stays QUEUED, held: out of chuted's own queue,
// cancellable as a running one, its reason Slurm's, logged once per change.
TEST(JobLifecycle, AHeldJobStaysQueuedOutOfTheQueueWithItsReasonAndRunsWhenTold) {
  TempDir dir;
  Daemon d(dir);
  const std::string id = d.job_in(v1::Job::QUEUED, "r");
  const auto counts = d.all_counts();
  ASSERT_TRUE(d.life.hold(id, "waiting to be submitted"));
  EXPECT_FALSE(d.life.hold(id, "again"));
  EXPECT_FALSE(d.store.next_queued_of("alice"));
  EXPECT_EQ(d.store.count_in_slots_by_owner(), (std::map<std::string, int>{{"alice", 1}}));
  EXPECT_TRUE(d.store.count_in_queue_by_owner().empty());
  EXPECT_EQ(d.store.ids_held(), std::vector<std::string>{id});
  const auto n = d.events(id).size();
  d.life.waiting(id, "waiting in Slurm: Resources (job 7)");
  d.life.waiting(id, "waiting in Slurm: Resources (job 7)");  // unchanged: nothing
  auto job = d.store.get(id, false);
  EXPECT_EQ(job->state(), v1::Job::QUEUED);
  EXPECT_EQ(job->reason(), "waiting in Slurm: Resources (job 7)");
  ASSERT_EQ(d.events(id).size(), n + 1);
  EXPECT_EQ(d.events(id).back().log().text(), "waiting in Slurm: Resources (job 7)");
  EXPECT_EQ(d.all_counts(), counts);  // no transition yet
  EXPECT_TRUE(d.store.request_cancel(id));
  // Its run begins; back in Slurm's queue (requeued) it is QUEUED, held, again.
  ASSERT_TRUE(d.life.transition(id, v1::Job::QUEUED, v1::Job::RUNNING, "running (Slurm job 7)"));
  EXPECT_TRUE(d.store.ids_held().empty());
  d.life.waiting(id, "waiting in Slurm: BeginTime (job 7)");
  job = d.store.get(id, false);
  EXPECT_EQ(job->state(), v1::Job::QUEUED);
  EXPECT_EQ(d.events(id).back().state().state(), v1::Job::QUEUED);
  EXPECT_EQ(d.store.ids_held(), std::vector<std::string>{id});
  EXPECT_FALSE(d.store.next_queued_of("alice"));
  ASSERT_TRUE(d.life.release(id, "back in the queue"));
  EXPECT_EQ(d.store.next_queued_of("alice"), id);
  EXPECT_FALSE(d.store.request_cancel(id));  // free and queued: cancelled at once instead
}

TEST(JobLifecycle, ExtendReopensTheEventsOfASucceededJobAndCountsOnce) {
  TempDir dir;
  Daemon d(dir);
  const std::string id = d.job_in(v1::Job::SUCCEEDED, "r");
  const auto n = d.events(id).size();
  const auto counts = d.all_counts();
  ASSERT_TRUE(d.life.extend(id, R"({"name":"longer"})", "extended"));
  EXPECT_EQ(d.store.get(id, false)->state(), v1::Job::QUEUED);
  EXPECT_EQ(d.store.spec_json(id), R"({"name":"longer"})");
  const auto events = d.events(id);
  ASSERT_EQ(events.size(), n + 1);
  EXPECT_EQ(events.back().state().state(), v1::Job::QUEUED);
  EXPECT_FALSE(d.hub.read(id, 0, std::chrono::milliseconds(0)).ended);
  EXPECT_EQ(d.metrics.transitions(v1::Job::SUCCEEDED, v1::Job::QUEUED), 1u);
  EXPECT_EQ(d.all_counts(), counts + 1);
  // Not SUCCEEDED any more: nothing happens.
  EXPECT_FALSE(d.life.extend(id, "{}", "again"));
  EXPECT_EQ(d.events(id).size(), n + 1);
}

// What a crash between the store and the events leaves, and its repair.
TEST(JobLifecycle, ReconcileLogsTheStoresStateOnceWhenTheEventsLackIt) {
  TempDir dir;
  Daemon d(dir);
  // Stored, not announced (a crash in SubmitJob).
  const std::string queued = d.store.insert("r1", "alice", "j", "{}", 10).job.id();
  EXPECT_TRUE(d.life.reconcile(*d.store.get(queued, false)));
  auto events = d.events(queued);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].state().state(), v1::Job::QUEUED);
  EXPECT_EQ(events[0].state().reason(), "submitted");
  EXPECT_FALSE(d.life.reconcile(*d.store.get(queued, false)));
  EXPECT_EQ(d.events(queued).size(), 1u);

  // Finished in the store, its events still RUNNING.
  const std::string ran = d.job_in(v1::Job::RUNNING, "r2");
  ASSERT_TRUE(d.store.transition(ran, {v1::Job::RUNNING}, v1::Job::SUCCEEDED, "finished"));
  const auto job = *d.store.get(ran, false);
  d.life.await_terminal_event(job, std::chrono::milliseconds(200));
  events = d.events(ran);
  EXPECT_EQ(events.back().state().state(), v1::Job::SUCCEEDED);
  EXPECT_EQ(events.back().state().reason(), "finished");
  EXPECT_TRUE(d.hub.read(ran, 0, std::chrono::milliseconds(0)).ended);

  // Extended in the store, its events still ending SUCCEEDED: they go on.
  ASSERT_TRUE(d.store.extend(ran, "{}", "extended"));
  EXPECT_TRUE(d.life.reconcile(*d.store.get(ran, false)));
  EXPECT_EQ(d.events(ran).back().state().state(), v1::Job::QUEUED);
  EXPECT_FALSE(d.hub.read(ran, 0, std::chrono::milliseconds(0)).ended);
}

}  // namespace
}  // namespace chute
