// chuted killed with SIGKILL at random moments, round after round, while
// several clients submit, watch, fetch and cancel: after every restart each
// accepted job is still there, a submit retried after its reply was lost
// makes no second job, no job runs twice at once, and at the end every job
// has finished and every results file matches the digest the daemon sends.
// The kill moments come from a seeded RNG; the seed is printed and
// CHUTE_CRASH_SEED replays it (CHUTE_CRASH_ROUNDS sets the rounds, >= 10).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include "core/results_file.h"
#include "tests/chuted_harness.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

bool terminal(v1::Job::State s) {
  return s == v1::Job::SUCCEEDED || s == v1::Job::FAILED || s == v1::Job::CANCELLED;
}

std::uint64_t env_or(const char* name, std::uint64_t fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::strtoull(v, nullptr, 10) : fallback;
}

grpc::Status get_job(v1::ChuteService::Stub& stub, const std::string& id, v1::Job* job) {
  v1::GetJobRequest req;
  req.set_job_id(id);
  auto ctx = deadline_context();
  return stub.GetJob(ctx.get(), req, job);
}

// A job that runs about two seconds and checkpoints often, so that a kill
// lands while it runs and the next daemon continues it.
v1::JobSpec medium_spec() {
  auto spec = settled_spec();
  spec.set_name("medium");
  spec.mutable_run()->set_equilibrate_tau(0.5);
  spec.mutable_run()->set_sample_tau(8.0);
  return spec;
}

// One FetchResults stream, every file checked against the size and SHA-256
// of its first chunk, and all three there. Returns the status; `files`
// gets the contents.
grpc::Status fetch_checked(v1::ChuteService::Stub& stub, const std::string& id,
                           std::map<std::string, std::string>* files, std::string* problem) {
  Fetched f = fetch_results(stub, id, 30);
  if (!f.status.ok()) return f.status;
  for (const std::string& p : f.problems) *problem += p + "; ";
  for (const char* name : {"spec.json", "results.h5", "events.jsonl"})
    if (!f.data.count(name)) *problem += std::string(name) + " missing; ";
  if (files) *files = std::move(f.data);
  return f.status;
}

// What the clients know, shared between them and the checks.
struct Ledger {
  std::mutex mutex;
  std::map<std::string, v1::JobSpec> pending;        // request_id: sent, no OK seen
  std::map<std::string, std::string> accepted;       // request_id -> job id
  std::map<std::string, v1::JobSpec> specs;          // request_id -> its spec, every one sent
  std::map<std::string, v1::Job::State> finished;    // job id -> terminal state a client saw
  std::set<std::string> cancel_asked;                // job ids
  // job id -> the state CancelJob answered OK with, while the job had not
  // ended yet (QUEUED, RUNNING or CANCELLED): it must end CANCELLED.
  std::map<std::string, v1::Job::State> cancel_accepted;
  std::vector<std::string> problems;                 // anything a client found wrong

  void problem(const std::string& p) {
    std::lock_guard lock(mutex);
    problems.push_back(p);
  }
  std::vector<std::string> job_ids() {
    std::lock_guard lock(mutex);
    std::vector<std::string> ids;
    for (const auto& [r, id] : accepted) ids.push_back(id);
    return ids;
  }
};

struct InFlight {
  std::atomic<int> submits{0}, watches{0}, fetches{0};
};

// RAII count of an RPC in flight.
class Flying {
 public:
  explicit Flying(std::atomic<int>& n) : n_(n) { ++n_; }
  ~Flying() { --n_; }
  Flying(const Flying&) = delete;
  Flying& operator=(const Flying&) = delete;

 private:
  std::atomic<int>& n_;
};

bool lost_to_the_kill(const grpc::Status& s) {
  return s.error_code() == grpc::StatusCode::UNAVAILABLE || s.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED ||
         s.error_code() == grpc::StatusCode::CANCELLED || s.error_code() == grpc::StatusCode::UNKNOWN ||
         s.error_code() == grpc::StatusCode::INTERNAL;
}

// One client for one daemon lifetime: submits every 0.5 to 3 s, and in
// between watches, fetches and now and then cancels, until `stop`.
void client(int index, int round, std::uint64_t seed, const std::string& address, Ledger& ledger,
            InFlight& flying, const std::atomic<bool>& stop) {
  std::mt19937_64 rng(seed * 1000003u + static_cast<std::uint64_t>(round) * 101u + static_cast<std::uint64_t>(index));
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto stub = v1::ChuteService::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
  int submitted = 0;
  using Clock = std::chrono::steady_clock;
  auto after = [&](double lo, double hi) {
    return Clock::now() + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(std::uniform_real_distribution<double>(lo, hi)(rng)));
  };
  auto next_submit = after(0.0, 1.0);
  auto pick = [&](const std::vector<std::string>& ids) {
    return ids[std::uniform_int_distribution<std::size_t>(0, ids.size() - 1)(rng)];
  };
  while (!stop) {
    const double r = u(rng);
    if (Clock::now() >= next_submit) {
      next_submit = after(0.5, 3.0);
      ++submitted;
      char request_id[64];  // not a string sum: GCC 12 warns wrongly (-Wrestrict) on that one
      std::snprintf(request_id, sizeof request_id, "c%d-r%d-%d", index, round, submitted);
      const v1::JobSpec spec = u(rng) < 0.4 ? medium_spec() : quick_spec();
      {
        std::lock_guard lock(ledger.mutex);
        ledger.pending[request_id] = spec;
        ledger.specs[request_id] = spec;
      }
      v1::Job job;
      grpc::Status s;
      {
        Flying f(flying.submits);
        s = submit(*stub, spec, &job, request_id);
      }
      if (s.ok()) {
        std::lock_guard lock(ledger.mutex);
        ledger.pending.erase(request_id);
        ledger.accepted[request_id] = job.id();
      } else if (!lost_to_the_kill(s)) {
        ledger.problem(std::string("submit ") + request_id + ": " + std::to_string(s.error_code()) + " " + s.error_message());
      }
    } else if (r < 0.5) {
      const auto ids = ledger.job_ids();
      if (ids.empty()) continue;
      const std::string id = pick(ids);
      // A short watch: numbers must increase; a terminal event is noted.
      auto ctx = deadline_context(1.0);
      v1::WatchJobRequest req;
      req.set_job_id(id);
      Flying f(flying.watches);
      auto reader = stub->WatchJob(ctx.get(), req);
      v1::WatchJobResponse msg;
      std::int64_t last = 0;
      while (reader->Read(&msg)) {
        if (!msg.has_event()) continue;
        if (msg.event().seq() <= last)
          ledger.problem("watch " + id + ": seq " + std::to_string(msg.event().seq()) + " after " +
                         std::to_string(last));
        last = msg.event().seq();
        if (msg.event().has_state() && terminal(msg.event().state().state())) {
          std::lock_guard lock(ledger.mutex);
          ledger.finished[id] = msg.event().state().state();
        }
      }
      reader->Finish();
    } else if (r < 0.95) {
      std::vector<std::string> done;
      {
        std::lock_guard lock(ledger.mutex);
        for (const auto& [id, state] : ledger.finished)
          if (state == v1::Job::SUCCEEDED) done.push_back(id);
      }
      if (done.empty()) continue;
      const std::string id = pick(done);
      std::string problem;
      grpc::Status s;
      {
        Flying f(flying.fetches);
        s = fetch_checked(*stub, id, nullptr, &problem);
      }
      if (s.ok() && !problem.empty()) ledger.problem("fetch " + id + ": " + problem);
      if (!s.ok() && !lost_to_the_kill(s))
        ledger.problem("fetch " + id + ": " + std::to_string(s.error_code()) + " " + s.error_message());
    } else {
      const auto ids = ledger.job_ids();
      if (ids.empty()) continue;
      const std::string id = pick(ids);
      {
        std::lock_guard lock(ledger.mutex);
        ledger.cancel_asked.insert(id);
      }
      v1::CancelJobRequest req;
      req.set_job_id(id);
      v1::Job job;
      auto ctx = deadline_context();
      const auto s = stub->CancelJob(ctx.get(), req, &job);
      if (s.ok() && job.state() != v1::Job::SUCCEEDED && job.state() != v1::Job::FAILED) {
        std::lock_guard lock(ledger.mutex);
        ledger.cancel_accepted.emplace(id, job.state());
      }
      if (!s.ok() && !lost_to_the_kill(s))
        ledger.problem("cancel " + id + ": " + std::to_string(s.error_code()) + " " + s.error_message());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(std::uniform_int_distribution<int>(5, 40)(rng)));
  }
}

// The job's events as one watch from 0 gives them, the job being finished.
std::vector<v1::JobEvent> all_events(v1::ChuteService::Stub& stub, const std::string& id) {
  std::vector<v1::JobEvent> events;
  for (const auto& m : watch_all(stub, id, 0, 60))
    if (m.has_event()) events.push_back(m.event());
  return events;
}

TEST(ChutedCrash, RandomKillsUnderLoadLoseNothing) {
  const std::uint64_t seed = env_or("CHUTE_CRASH_SEED", std::random_device{}());
  const int rounds = static_cast<int>(std::max<std::uint64_t>(10, env_or("CHUTE_CRASH_ROUNDS", 10)));
  std::printf("crash test: seed %llu (CHUTE_CRASH_SEED=%llu replays it), %d rounds\n",
              static_cast<unsigned long long>(seed), static_cast<unsigned long long>(seed), rounds);
  RecordProperty("seed", std::to_string(seed));
  std::mt19937_64 rng(seed);
  constexpr int kClients = 3;

  TempDir dir;
  const fs::path data = dir / "data";
  // A fixed port, so that every daemon of the test is at the same address.
  const std::string address = "127.0.0.1:" + std::to_string(free_port());
  const std::vector<std::string> flags = {"--listen", address, "--workers", "2", "--progress-interval", "0.05",
                                          "--checkpoint-interval-tau", "0.5"};
  Ledger ledger;
  int retried_found = 0, retried_created = 0, kills_with_submit = 0, kills_with_fetch = 0, kills_with_watch = 0,
      kills_with_running = 0;

  for (int round = 0; round <= rounds; ++round) {
    Chuted d(data, flags);
    // Every job a client was told about is there, as it was.
    std::map<std::string, std::string> accepted;
    std::map<std::string, v1::Job::State> finished;
    {
      std::lock_guard lock(ledger.mutex);
      accepted = ledger.accepted;
      finished = ledger.finished;
    }
    for (const auto& [request_id, id] : accepted) {
      v1::Job job;
      const auto s = get_job(d.stub(), id, &job);
      ASSERT_TRUE(s.ok()) << "round " << round << ": accepted job " << id << " lost: " << s.error_message();
      EXPECT_EQ(job.request_id(), request_id);
      if (finished.count(id)) {
        EXPECT_EQ(job.state(), finished[id]) << "job " << id << " changed after it ended";
      }
    }
    // A submit whose reply the kill took is retried with its request_id:
    // the job it may have made is returned, never a second one.
    std::map<std::string, v1::JobSpec> pending;
    {
      std::lock_guard lock(ledger.mutex);
      pending.swap(ledger.pending);
    }
    for (const auto& [request_id, spec] : pending) {
      v1::SubmitJobRequest req;
      req.set_request_id(request_id);
      // No owner, as submit() sends: the daemon takes the caller's.
      *req.mutable_spec() = spec;
      v1::SubmitJobResponse resp;
      auto ctx = deadline_context();
      const auto s = d.stub().SubmitJob(ctx.get(), req, &resp);
      ASSERT_TRUE(s.ok()) << request_id << ": " << s.error_message();
      (resp.created() ? retried_created : retried_found)++;
      std::lock_guard lock(ledger.mutex);
      ledger.accepted[request_id] = resp.job().id();
    }
    // And a request_id that was answered gives the same job again.
    if (!accepted.empty()) {
      const auto& [request_id, id] = *std::next(accepted.begin(), static_cast<long>(rng() % accepted.size()));
      v1::SubmitJobRequest req;
      req.set_request_id(request_id);
      // No owner, as submit() sends: the daemon takes the caller's.
      {
        std::lock_guard lock(ledger.mutex);
        *req.mutable_spec() = ledger.specs.at(request_id);
      }
      v1::SubmitJobResponse resp;
      auto ctx = deadline_context();
      const auto s = d.stub().SubmitJob(ctx.get(), req, &resp);
      ASSERT_TRUE(s.ok()) << request_id << ": " << s.error_code() << " " << s.error_message();
      EXPECT_FALSE(resp.created());
      EXPECT_EQ(resp.job().id(), id);
    }
    if (round == rounds) break;  // the last daemon lives on to finish every job

    std::atomic<bool> stop{false};
    InFlight flying;
    std::vector<std::thread> clients;
    for (int c = 0; c < kClients; ++c)
      clients.emplace_back(client, c, round, seed, address, std::ref(ledger), std::ref(flying), std::cref(stop));
    // The kill: at a random moment, or at the first submit or fetch in
    // flight after one (so that those are hit too, not only by luck).
    const int kill_ms = std::uniform_int_distribution<int>(500, 3000)(rng);
    const int mode = static_cast<int>(rng() % 3);
    const char* const kModes[] = {"at a random moment", "during a submit", "during a fetch"};
    std::this_thread::sleep_for(std::chrono::milliseconds(kill_ms));
    // What runs at the kill (the store's view a moment before it).
    v1::ListJobsRequest running_req;
    running_req.add_states(v1::Job::RUNNING);
    v1::ListJobsResponse running;
    auto ctx = deadline_context();
    d.stub().ListJobs(ctx.get(), running_req, &running);
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    while (mode != 0 && (mode == 1 ? flying.submits : flying.fetches) == 0 &&
           std::chrono::steady_clock::now() < give_up)
      std::this_thread::yield();
    const int submits = flying.submits, fetches = flying.fetches, watches = flying.watches;
    d.kill9();
    stop = true;
    for (auto& t : clients) t.join();
    kills_with_submit += submits > 0;
    kills_with_fetch += fetches > 0;
    kills_with_watch += watches > 0;
    kills_with_running += running.jobs_size() > 0;
    std::printf("round %d: killed %s after %d ms: %d job(s) running, %d submit(s), %d watch(es), %d fetch(es) in "
                "flight\n", round, kModes[mode], kill_ms, running.jobs_size(), submits, watches, fetches);
  }

  // The last daemon runs everything to the end.
  Chuted d(data, flags);
  const auto ids = ledger.job_ids();
  std::set<std::string> cancel_asked;
  std::map<std::string, v1::Job::State> cancel_accepted;
  {
    std::lock_guard lock(ledger.mutex);
    cancel_asked = ledger.cancel_asked;
    cancel_accepted = ledger.cancel_accepted;
  }
  int succeeded = 0, cancelled = 0, requeued_while_running = 0, cancelled_by_recovery = 0, cancels_of_running = 0;
  std::set<std::string> distinct(ids.begin(), ids.end());
  EXPECT_EQ(distinct.size(), ids.size()) << "two request_ids got the same job";
  for (const auto& id : ids) {
    const v1::Job job = wait_terminal(d.stub(), id, 240);
    ASSERT_TRUE(terminal(job.state())) << "job " << id << " did not finish";
    if (cancel_accepted.count(id)) {
      // An accepted cancel holds, even when a kill came before the job
      // had stopped.
      EXPECT_EQ(job.state(), v1::Job::CANCELLED)
          << id << ": CancelJob answered OK (" << v1::Job::State_Name(cancel_accepted[id]) << "), then "
          << job.reason();
      cancels_of_running += cancel_accepted[id] == v1::Job::RUNNING;
      cancelled_by_recovery += job.reason() == "cancelled (the daemon restarted before the job stopped)";
    } else if (cancel_asked.count(id)) {
      // The cancel was lost to a kill before it was answered, or came
      // after the job had ended.
      EXPECT_TRUE(job.state() == v1::Job::SUCCEEDED || job.state() == v1::Job::CANCELLED) << id << ": " << job.reason();
    } else {
      EXPECT_EQ(job.state(), v1::Job::SUCCEEDED) << id << ": " << job.reason();
    }
    succeeded += job.state() == v1::Job::SUCCEEDED;
    cancelled += job.state() == v1::Job::CANCELLED;

    // The events: numbered 1, 2, 3, ... without gaps, one terminal state
    // change, last; a job is claimed only from the queue: between two
    // RUNNING there is always a QUEUED (a job run twice at once would show
    // RUNNING twice in a row).
    const auto events = all_events(d.stub(), id);
    ASSERT_FALSE(events.empty()) << id;
    std::vector<v1::Job::State> states;
    for (std::size_t i = 0; i < events.size(); ++i) {
      ASSERT_EQ(events[i].seq(), static_cast<std::int64_t>(i) + 1) << id;
      if (events[i].has_state()) states.push_back(events[i].state().state());
    }
    ASSERT_TRUE(events.back().has_state()) << id;
    EXPECT_EQ(events.back().state().state(), job.state()) << id;
    ASSERT_FALSE(states.empty());
    EXPECT_EQ(states.front(), v1::Job::QUEUED) << id << ": the first state change is not QUEUED";
    v1::Job::State before = v1::Job::STATE_UNSPECIFIED;
    for (std::size_t i = 0; i < states.size(); ++i) {
      if (i + 1 < states.size()) {
        EXPECT_FALSE(terminal(states[i])) << id << ": events after the terminal one";
      }
      if (states[i] == v1::Job::RUNNING) {
        EXPECT_EQ(before, v1::Job::QUEUED) << id << ": RUNNING not from QUEUED";
      }
      if (states[i] == v1::Job::QUEUED && before == v1::Job::RUNNING) ++requeued_while_running;
      before = states[i];
    }

    if (job.state() != v1::Job::SUCCEEDED) continue;
    std::map<std::string, std::string> files;
    std::string problem;
    const auto s = fetch_checked(d.stub(), id, &files, &problem);
    ASSERT_TRUE(s.ok()) << id << ": " << s.error_message();
    EXPECT_TRUE(problem.empty()) << id << ": " << problem;
    // A sound HDF5 file: the signature, and the core reads it back whole.
    const std::string& h5 = files["results.h5"];
    ASSERT_GE(h5.size(), 8u);
    EXPECT_EQ(h5.substr(0, 8), std::string("\x89HDF\r\n\x1a\n", 8)) << id;
    const fs::path copy = dir / (id + ".h5");
    std::ofstream(copy, std::ios::binary) << h5;
    const RunResults r = read_results_file(copy.string());
    EXPECT_FALSE(r.interrupted) << id;
    EXPECT_GT(r.steps_sample, 0) << id;
    fs::remove(copy);
  }
  {
    std::lock_guard lock(ledger.mutex);
    for (const auto& p : ledger.problems) ADD_FAILURE() << p;
  }
  // The kills hit what they were meant to hit.
  EXPECT_GT(kills_with_running, 0) << "no kill landed while a job ran";
  EXPECT_GT(requeued_while_running, 0) << "no job was requeued after a kill";
  EXPECT_GT(succeeded, 0);
  std::printf(
      "crash test: %d rounds, %zu jobs accepted (%d succeeded, %d cancelled), %d requeued by a kill; cancels "
      "accepted for a running job %d (%d of them ended by the recovery after a kill); kills with a job "
      "running %d, with a submit in flight %d, a watch %d, a fetch %d; pending submits retried: %d found (reply lost), "
      "%d created\n",
      rounds, ids.size(), succeeded, cancelled, requeued_while_running, cancels_of_running, cancelled_by_recovery,
      kills_with_running, kills_with_submit,
      kills_with_watch, kills_with_fetch, retried_found, retried_created);
  RecordProperty("rounds", rounds);
  RecordProperty("jobs", static_cast<int>(ids.size()));
}

// A crash between the store recording that a job ended and its terminal
// event reaching events.jsonl (the worker does one, then the other) leaves
// exactly this: a SUCCEEDED job whose events stop short. Made here by
// cutting that last line, since a kill lands in the gap only by rare luck.
// Its watchers must still get the terminal event and end, and its fetched
// events.jsonl end with it.
TEST(ChutedCrash, JobEndedInTheStoreButNotInItsEventsStillEndsForWatchers) {
  TempDir dir;
  const fs::path data = dir / "data";
  v1::Job job;
  {
    Chuted d(data);
    ASSERT_TRUE(submit(d.stub(), quick_spec(), &job).ok());
    ASSERT_EQ(wait_terminal(d.stub(), job.id()).state(), v1::Job::SUCCEEDED);
    ASSERT_EQ(d.terminate().exit_status, 0);
  }
  const fs::path events = data / "jobs" / job.id() / "events.jsonl";
  std::vector<std::string> lines;
  {
    std::ifstream in(events);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
  }
  ASSERT_GE(lines.size(), 2u);
  ASSERT_NE(lines.back().find("SUCCEEDED"), std::string::npos) << lines.back();
  lines.pop_back();
  {
    std::ofstream out(events, std::ios::trunc);
    for (const auto& line : lines) out << line << "\n";
  }

  Chuted d(data);
  grpc::Status status;
  const auto messages = watch_all(d.stub(), job.id(), 0, 20, &status);
  ASSERT_TRUE(status.ok()) << "the watch did not end: " << status.error_message();
  ASSERT_TRUE(messages.back().has_event() && messages.back().event().has_state());
  EXPECT_EQ(messages.back().event().state().state(), v1::Job::SUCCEEDED);
  EXPECT_EQ(messages.back().event().seq(), static_cast<std::int64_t>(lines.size()) + 1);
  std::map<std::string, std::string> files;
  std::string problem;
  ASSERT_TRUE(fetch_checked(d.stub(), job.id(), &files, &problem).ok());
  EXPECT_TRUE(problem.empty()) << problem;
  EXPECT_NE(files["events.jsonl"].rfind("SUCCEEDED"), std::string::npos);
  EXPECT_GT(files["events.jsonl"].rfind("SUCCEEDED"), files["events.jsonl"].rfind("\n", files["events.jsonl"].size() - 2));
}

// "No job runs twice at once" across daemons: a second chuted on the same
// data directory would requeue the first one's running job and run it too.
TEST(ChutedCrash, SecondDaemonOnTheSameDataDirectoryRefusesToStart) {
  TempDir dir;
  const fs::path data = dir / "data";
  auto first = std::make_unique<Chuted>(data);
  v1::Job job, before;
  ASSERT_TRUE(submit(first->stub(), slow_spec(), &job).ok());
  ASSERT_TRUE(eventually([&] { return get_job(first->stub(), job.id(), &before).ok() && before.state() == v1::Job::RUNNING; }));

  const auto second = run_process(
      {CHUTED_BIN, "--listen", "127.0.0.1:0", "--data-dir", data.string(), "--log-level", "warn", "--insecure-no-auth"},
      15);
  EXPECT_FALSE(second.timed_out) << "a second chuted ran on the same data directory";
  EXPECT_EQ(second.exit_status, 1) << second.out << second.err;
  EXPECT_NE((second.out + second.err).find("in use by another chuted"), std::string::npos) << second.out << second.err;

  // The first daemon is untouched: the job runs on from the same start (a
  // second claim would have set a new one), its address file is still there.
  v1::Job now;
  ASSERT_TRUE(get_job(first->stub(), job.id(), &now).ok());
  EXPECT_EQ(now.state(), v1::Job::RUNNING);
  EXPECT_EQ(now.start_time_unix_ms(), before.start_time_unix_ms());
  std::string address;
  std::getline(std::ifstream(data / "chuted.addr"), address);
  EXPECT_EQ(address, first->address());

  // The lock dies with its daemon, even by SIGKILL: the next one starts and
  // takes the job over.
  first->kill9();
  first.reset();
  Chuted next(data);
  EXPECT_TRUE(eventually([&] {
    v1::Job j;
    return get_job(next.stub(), job.id(), &j).ok() && j.state() == v1::Job::RUNNING &&
           j.start_time_unix_ms() > before.start_time_unix_ms();
  }));
}

}  // namespace
}  // namespace chute
