// chuted stopped by SIGTERM or killed with SIGKILL while jobs run and
// queue: at the next start on the same data directory every job finishes,
// and the interrupted one, resumed from its checkpoint (on simulated or on
// wall time), gives exactly the results of an uninterrupted run. A cancel
// accepted for a running job holds across a kill that comes before the job
// has stopped.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <ostream>
#include <thread>

#include "core/results_file.h"
#include "server/job_store.h"
#include "tests/chuted_harness.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

void expect_same_results(const RunResults& a, const RunResults& b) {
  EXPECT_EQ(a.steps_equilibrate, b.steps_equilibrate);
  EXPECT_EQ(a.steps_sample, b.steps_sample);
  EXPECT_EQ(a.timeseries.t, b.timeseries.t);
  EXPECT_EQ(a.timeseries.ke_per_particle, b.timeseries.ke_per_particle);
  EXPECT_EQ(a.timeseries.vx_mean, b.timeseries.vx_mean);
  EXPECT_EQ(a.timeseries.n_c, b.timeseries.n_c);
  EXPECT_EQ(a.profiles.z, b.profiles.z);
  EXPECT_EQ(a.profiles.phi, b.profiles.phi);
  EXPECT_EQ(a.profiles.vx, b.profiles.vx);
  EXPECT_EQ(a.profiles.stress_measured, b.profiles.stress_measured);
  EXPECT_EQ(a.contacts.linear_density, b.contacts.linear_density);
  EXPECT_EQ(a.contacts.bulk.count, b.contacts.bulk.count);
  EXPECT_EQ(a.contacts.bulk.mean_tau_star, b.contacts.bulk.mean_tau_star);
  EXPECT_EQ(a.rheology.fit.kappa, b.rheology.fit.kappa);
  EXPECT_EQ(a.rheology.omega_mid, b.rheology.omega_mid);
}

// The job's events from 1 on: numbered without gaps, ending SUCCEEDED.
std::vector<v1::JobEvent> all_events(v1::ChuteService::Stub& stub, const std::string& id) {
  std::vector<v1::JobEvent> events;
  for (const auto& m : watch_all(stub, id, 0, 60))
    if (m.has_event()) events.push_back(m.event());
  for (std::size_t i = 0; i < events.size(); ++i) EXPECT_EQ(events[i].seq(), static_cast<std::int64_t>(i) + 1);
  return events;
}

bool has_log(const std::vector<v1::JobEvent>& events, const std::string& text) {
  for (const auto& e : events)
    if (e.has_log() && e.log().text().find(text) != std::string::npos) return true;
  return false;
}

// The same spec run uninterrupted by `chute run`.
RunResults reference_run(const fs::path& spec_json, const fs::path& out) {
  const auto r = run_process({CHUTE_BIN, "run", spec_json.string(), "--out", out.string()}, 300);
  EXPECT_EQ(r.exit_status, 0) << r.err;
  return read_results_file((out / "results.h5").string());
}

struct Interruption {
  bool crash;       // kill -9, or SIGTERM
  bool wall_clock;  // checkpoints on wall time only (the simulated interval far beyond the run)
};
void PrintTo(const Interruption& i, std::ostream* os) {
  *os << (i.crash ? "kill -9" : "SIGTERM") << (i.wall_clock ? ", checkpoints on wall time" : "");
}
class Recovery : public ::testing::TestWithParam<Interruption> {};

TEST_P(Recovery, EveryJobSucceedsAndTheResumedOneMatchesAnUninterruptedRun) {
  const bool crash = GetParam().crash;
  TempDir dir;
  const fs::path data = dir / "data";
  const std::vector<std::string> flags =
      GetParam().wall_clock
          ? std::vector<std::string>{"--checkpoint-interval-tau", "1e6", "--checkpoint-wall-minutes", "0.005",
                                     "--progress-interval", "0.1"}
          : std::vector<std::string>{"--checkpoint-interval-tau", "0.2", "--progress-interval", "0.1"};
  std::string long_id, queued_id;
  {
    Chuted d(data, flags);
    v1::Job a, b;
    ASSERT_TRUE(submit(d.stub(), slow_spec(20.0), &a).ok());
    ASSERT_TRUE(submit(d.stub(), quick_spec(), &b).ok());
    long_id = a.id();
    queued_id = b.id();
    // Stop it once it has checkpointed at least once, well before the end.
    ASSERT_TRUE(eventually([&] { return fs::exists(data / "jobs" / long_id / "checkpoint.h5"); }, 120));
    const v1::Job now = get_job(d.stub(), long_id);
    ASSERT_EQ(now.state(), v1::Job::RUNNING) << "the job ended before it could be interrupted";
    if (crash) {
      d.kill9();
    } else {
      const auto r = d.terminate();
      EXPECT_EQ(r.exit_status, 0) << r.err;
    }
  }
  {
    Chuted d(data, flags);
    EXPECT_EQ(wait_terminal(d.stub(), long_id, 300).state(), v1::Job::SUCCEEDED);
    EXPECT_EQ(wait_terminal(d.stub(), queued_id, 300).state(), v1::Job::SUCCEEDED);
    const auto events = all_events(d.stub(), long_id);
    ASSERT_FALSE(events.empty());
    EXPECT_EQ(events.back().state().state(), v1::Job::SUCCEEDED);
    EXPECT_TRUE(has_log(events, "resuming")) << "the job continued from its checkpoint";
    EXPECT_FALSE(fs::exists(data / "jobs" / long_id / "checkpoint.h5"));
  }
  const RunResults resumed = read_results_file((data / "jobs" / long_id / "results.h5").string());
  const RunResults uninterrupted = reference_run(data / "jobs" / long_id / "spec.json", dir / "reference");
  expect_same_results(resumed, uninterrupted);
}

INSTANTIATE_TEST_SUITE_P(Chuted, Recovery,
                         ::testing::Values(Interruption{true, false}, Interruption{false, false},
                                           Interruption{true, true}),
                         [](const auto& run) {
                           return std::string(run.param.crash ? "Kill9" : "Sigterm") +
                                  (run.param.wall_clock ? "WallClockCheckpoints" : "");
                         });

// CancelJob on a RUNNING job answers OK once the cancel is in the store;
// the worker stops the job (a checkpoint, then CANCELLED) a moment later.
// A kill in between used to requeue the job, which then ran to SUCCEEDED.
// The kill comes right after the answer; the store, read after it, tells
// whether it came before the worker had stored CANCELLED (the window this
// test is about), so the test tries a few times to hit it. Either way the
// job ends CANCELLED and never runs again.
TEST(Chuted, ACancelAcceptedForARunningJobHoldsWhenTheDaemonIsKilledBeforeTheJobStops) {
  constexpr int kTries = 5;
  int hit = 0;
  for (int attempt = 0; attempt < kTries && hit == 0; ++attempt) {
    TempDir dir;
    const fs::path data = dir / "data";
    std::string id;
    {
      Chuted d(data);
      v1::Job job;
      ASSERT_TRUE(submit(d.stub(), slow_spec(), &job).ok());
      id = job.id();
      ASSERT_TRUE(eventually([&] { return get_job(d.stub(), id).state() == v1::Job::RUNNING; }, 60));
      v1::CancelJobRequest req;
      req.set_job_id(id);
      v1::Job after;
      auto ctx = deadline_context();
      ASSERT_TRUE(d.stub().CancelJob(ctx.get(), req, &after).ok());
      d.kill9();
    }
    {
      server::JobStore store((data / "jobs.db").string());
      const auto stored = store.get(id, false);
      ASSERT_TRUE(stored);
      EXPECT_TRUE(store.cancel_requested(id)) << "the accepted cancel is not in the store";
      if (stored->state() == v1::Job::RUNNING)
        ++hit;
      else
        EXPECT_EQ(stored->state(), v1::Job::CANCELLED) << stored->reason();
    }
    Chuted d(data);
    const v1::Job job = wait_terminal(d.stub(), id, 60);
    EXPECT_EQ(job.state(), v1::Job::CANCELLED) << job.reason();
    if (hit) {
      EXPECT_EQ(job.reason(), "cancelled (the daemon restarted before the job stopped)");
    }
    // It does not run again: one RUNNING in its events, none after the
    // cancel, CANCELLED last; and nothing follows later.
    const auto events = all_events(d.stub(), id);
    ASSERT_FALSE(events.empty());
    std::vector<v1::Job::State> states;
    for (const auto& e : events)
      if (e.has_state()) states.push_back(e.state().state());
    EXPECT_EQ(states, (std::vector<v1::Job::State>{v1::Job::QUEUED, v1::Job::RUNNING, v1::Job::CANCELLED}));
    EXPECT_TRUE(events.back().has_state());
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const v1::Job later = get_job(d.stub(), id);
    EXPECT_EQ(later.state(), v1::Job::CANCELLED);
    EXPECT_EQ(later.last_seq(), events.back().seq());
    EXPECT_FALSE(fs::exists(data / "jobs" / id / "checkpoint.h5"));
  }
  if (hit == 0)
    std::printf("the worker stored CANCELLED before the kill in all %d tries: the crash window was not hit\n",
                kTries);
}

}  // namespace
}  // namespace chute
