// The daemon's parts without a process: the one error-to-status mapping,
// the store's compare-and-set states, idempotent inserts, per-owner limits,
// schema migration and durable cancels, the fair-share turns, the event
// hub's numbering across a restart, and the service while draining.
#include <gtest/gtest.h>
#include <unistd.h>

#include <grpcpp/server_context.h>
#include <sqlite3.h>

#include <fstream>
#include <map>

#include "core/validation_error.h"
#include "jobs/job_dir.h"
#include "jobs/spec_error.h"
#include "server/chute_service.h"
#include "server/event_hub.h"
#include "server/fair_share.h"
#include "server/grpc_status.h"
#include "server/job_store.h"
#include "server/options.h"
#include "server/scheduler.h"
#include "server/service_errors.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;
using server::to_grpc_status;

template <class E, class... Args>
grpc::Status status_of(Args&&... args) {
  try {
    throw E(std::forward<Args>(args)...);
  } catch (...) {
    return to_grpc_status(std::current_exception());
  }
}

TEST(GrpcStatus, EveryErrorHasItsCode) {
  auto s = status_of<ValidationError>("contact.restitution", "1.5", "(0, 1]");
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(s.error_message().rfind("spec.contact.restitution", 0), 0u) << s.error_message();
  s = status_of<job::MissingFieldError>("geometry.flowing_particles");
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(s.error_message(), "spec.geometry.flowing_particles is required");
  EXPECT_EQ(status_of<job::SpecParseError>("x").error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status_of<server::BadRequestError>("x").error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status_of<server::NotFoundError>("x").error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(status_of<server::PreconditionError>("x").error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(status_of<server::QueueFullError>("x").error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(status_of<server::LimitError>("x").error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(status_of<server::DrainingError>("x").error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(status_of<server::ConflictError>("x").error_code(), grpc::StatusCode::ALREADY_EXISTS);
  EXPECT_EQ(status_of<std::runtime_error>("x").error_code(), grpc::StatusCode::INTERNAL);
}

TEST(JobStore, InsertIsIdempotentAndStatesAreCompareAndSet) {
  TempDir dir;
  server::JobStore store((dir / "jobs.db").string());
  const auto a = store.insert("r1", "alice", "a", "{}", 10);
  const auto again = store.insert("r1", "bob", "other", "{}", 10);
  EXPECT_TRUE(a.created);
  EXPECT_FALSE(again.created);
  EXPECT_EQ(again.job.id(), a.job.id());
  EXPECT_EQ(again.job.owner(), "alice");
  const std::string& id = a.job.id();
  EXPECT_TRUE(store.transition(id, {v1::Job::QUEUED}, v1::Job::RUNNING, "running"));
  EXPECT_FALSE(store.transition(id, {v1::Job::QUEUED}, v1::Job::CANCELLED, "late cancel"));
  EXPECT_TRUE(store.transition(id, {v1::Job::RUNNING}, v1::Job::SUCCEEDED, "done"));
  const auto job = store.get(id, false);
  ASSERT_TRUE(job);
  EXPECT_EQ(job->state(), v1::Job::SUCCEEDED);
  EXPECT_GT(job->end_time_unix_ms(), 0);
  // The queue limit counts queued jobs only.
  store.insert("r2", "alice", "b", "{}", 1);
  EXPECT_THROW(store.insert("r3", "alice", "c", "{}", 1), server::QueueFullError);
}

TEST(JobStore, ADatabaseOfTheFirstVersionGetsTheNewColumns) {
  TempDir dir;
  const std::string path = (dir / "jobs.db").string();
  {
    // The schema and a row as the first chuted wrote them.
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    const char* sql =
        "CREATE TABLE jobs (id TEXT PRIMARY KEY, request_id TEXT NOT NULL UNIQUE, owner TEXT NOT NULL,"
        " name TEXT NOT NULL, spec_json TEXT NOT NULL, state INTEGER NOT NULL,"
        " reason TEXT NOT NULL DEFAULT '', create_ms INTEGER NOT NULL,"
        " start_ms INTEGER NOT NULL DEFAULT 0, end_ms INTEGER NOT NULL DEFAULT 0, live BLOB);"
        "INSERT INTO jobs (id, request_id, owner, name, spec_json, state, create_ms)"
        " VALUES ('jold', 'r-old', 'alice', 'old', '{}', 1, 1000);";
    ASSERT_EQ(sqlite3_exec(db, sql, nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  server::JobStore store(path);
  const auto old = store.get("jold", false);
  ASSERT_TRUE(old);
  EXPECT_EQ(old->owner(), "alice");
  EXPECT_EQ(old->priority(), 0);
  EXPECT_EQ(old->removed_time_unix_ms(), 0);
  EXPECT_FALSE(store.cancel_requested("jold"));
  const auto added = store.insert("r-new", "alice", "new", "{}", 10, 0, 7);
  EXPECT_EQ(added.job.priority(), 7);
  // Higher priority first within the owner's queue.
  EXPECT_EQ(store.next_queued_of("alice"), added.job.id());
  EXPECT_EQ(store.count_by_owner(v1::Job::QUEUED).at("alice"), 2);
}

TEST(JobStore, ACancelOfARunningJobSurvivesReopeningAndRecoveryEndsItCancelled) {
  TempDir dir;
  const std::string path = (dir / "jobs.db").string();
  std::string cancelled, other;
  {
    server::JobStore store(path);
    cancelled = store.insert("r1", "alice", "a", "{}", 10).job.id();
    other = store.insert("r2", "alice", "b", "{}", 10).job.id();
    // Only a RUNNING job takes a cancel request.
    EXPECT_FALSE(store.request_cancel(cancelled));
    EXPECT_FALSE(store.request_cancel("jnone"));
    for (const auto& id : {cancelled, other})
      ASSERT_TRUE(store.transition(id, {v1::Job::QUEUED}, v1::Job::RUNNING, "running"));
    EXPECT_TRUE(store.request_cancel(cancelled));
    EXPECT_TRUE(store.request_cancel(cancelled));  // again: still requested
    EXPECT_TRUE(store.cancel_requested(cancelled));
    EXPECT_FALSE(store.cancel_requested(other));
  }  // a crash: both still RUNNING
  server::JobStore store(path);
  EXPECT_TRUE(store.cancel_requested(cancelled));
  EXPECT_FALSE(store.cancel_requested(other));
  server::Options options;
  server::EventHub hub(dir / "jobs");
  for (const auto& id : {cancelled, other}) {
    hub.append_state(id, v1::Job::QUEUED, "submitted");
    hub.append_state(id, v1::Job::RUNNING, "running");
  }
  server::Scheduler scheduler(options, dir / "jobs", store, hub);  // never started
  scheduler.recover();
  const auto job = store.get(cancelled, false);
  ASSERT_TRUE(job);
  EXPECT_EQ(job->state(), v1::Job::CANCELLED);
  EXPECT_EQ(job->reason(), "cancelled (the daemon restarted before the job stopped)");
  EXPECT_GT(job->end_time_unix_ms(), 0);
  const auto events = hub.read(cancelled, 0, std::chrono::milliseconds(0));
  ASSERT_EQ(events.events.size(), 3u);
  EXPECT_EQ(events.events.back().state().state(), v1::Job::CANCELLED);
  EXPECT_TRUE(events.ended);
  // The job without a cancel goes back to the queue, as before.
  EXPECT_EQ(store.get(other, false)->state(), v1::Job::QUEUED);
  EXPECT_EQ(hub.read(other, 0, std::chrono::milliseconds(0)).events.back().state().state(), v1::Job::QUEUED);
}

TEST(JobStore, PerOwnerQueueLimitNamesTheOwnerAndTheLimit) {
  TempDir dir;
  server::JobStore store((dir / "jobs.db").string());
  store.insert("a1", "alice", "a", "{}", 10, 2);
  store.insert("a2", "alice", "a", "{}", 10, 2);
  try {
    store.insert("a3", "alice", "a", "{}", 10, 2);
    ADD_FAILURE() << "no QueueFullError";
  } catch (const server::QueueFullError& e) {
    EXPECT_NE(std::string(e.what()).find("'alice' has 2 jobs queued already (--max-queued-per-user 2)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(store.insert("b1", "bob", "b", "{}", 10, 2));
  // A repeated request_id is no new job, whatever the limits.
  EXPECT_FALSE(store.insert("a1", "alice", "a", "{}", 10, 2).created);
}

TEST(FairShare, OwnersTakeTurnsAfterTheLastServedSkippingThoseAtTheirLimit) {
  const std::map<std::string, int> queued = {{"alice", 49}, {"bob", 1}, {"carol", 3}};
  EXPECT_EQ(server::next_owner(queued, {}, "", 0), "alice");
  EXPECT_EQ(server::next_owner(queued, {}, "alice", 0), "bob");
  EXPECT_EQ(server::next_owner(queued, {}, "bob", 0), "carol");
  EXPECT_EQ(server::next_owner(queued, {}, "carol", 0), "alice");  // wraps
  EXPECT_EQ(server::next_owner(queued, {}, "dave", 0), "alice");   // an owner with none queued now
  EXPECT_EQ(server::next_owner({{"alice", 49}}, {}, "alice", 0), "alice");
  // alice runs 2 of at most 2: bob, then carol, then bob again.
  const std::map<std::string, int> running = {{"alice", 2}, {"bob", 1}};
  EXPECT_EQ(server::next_owner(queued, running, "", 2), "bob");
  EXPECT_EQ(server::next_owner(queued, running, "bob", 2), "carol");
  EXPECT_EQ(server::next_owner(queued, running, "carol", 2), "bob");
  EXPECT_EQ(server::next_owner({{"alice", 49}}, running, "", 2), std::nullopt);
  EXPECT_EQ(server::next_owner({{"alice", 49}}, running, "", 0), "alice");  // 0: no limit
}

TEST(EventHub, NumbersContinueAfterARestartAndEndAtTheTerminalState) {
  TempDir dir;
  {
    server::EventHub hub(dir.path());
    EXPECT_EQ(hub.append_state("j1", v1::Job::QUEUED, "submitted"), 1);
    EXPECT_EQ(hub.append_log("j1", "info", "hello"), 2);
  }
  // A torn last line, as a crash mid-write leaves it, is dropped.
  { std::ofstream(dir / "j1" / job::kEventsFile, std::ios::app) << "{\"seq\":\"3\",\"log"; }
  server::EventHub hub(dir.path());
  EXPECT_EQ(hub.last_seq("j1"), 2);
  EXPECT_EQ(hub.append_state("j1", v1::Job::CANCELLED, "cancelled"), 3);
  EXPECT_EQ(hub.append_log("j1", "info", "too late"), 0);
  const auto batch = hub.read("j1", 1, std::chrono::milliseconds(0));
  ASSERT_EQ(batch.events.size(), 2u);
  EXPECT_EQ(batch.events[0].seq(), 2);
  EXPECT_TRUE(batch.ended);
}

TEST(EventHub, EndedJobsLeaveMemoryAndAreReadBackFromTheirFile) {
  TempDir dir;
  server::EventHub hub(dir.path());
  for (int j = 0; j < 50; ++j) {
    const std::string id = "j" + std::to_string(j);
    hub.append_state(id, v1::Job::QUEUED, "submitted");
    hub.append_log(id, "info", "line of " + id);
    if (j % 2 == 0) hub.append_state(id, v1::Job::SUCCEEDED, "done");
  }
  // Only the 25 jobs that have not ended stay in memory.
  EXPECT_EQ(hub.logs_in_memory(), 25u);
  EXPECT_EQ(hub.last_seq("j4"), 3);
  EXPECT_EQ(hub.logs_in_memory(), 25u) << "last_seq of an ended job needs no reload";
  // A late watcher of an ended job gets all its events back from the file.
  const auto batch = hub.read("j4", 0, std::chrono::milliseconds(0));
  ASSERT_EQ(batch.events.size(), 3u);
  EXPECT_EQ(batch.events[1].log().text(), "line of j4");
  EXPECT_TRUE(batch.ended);
  EXPECT_EQ(hub.logs_in_memory(), 25u);
  EXPECT_EQ(hub.append_log("j4", "info", "after the end"), 0);
  // The live ones go on numbering.
  EXPECT_EQ(hub.append_state("j5", v1::Job::RUNNING, "running"), 3);
}

TEST(ChuteServiceImpl, SubmitWhileDrainingIsUnavailable) {
  TempDir dir;
  server::Options options;
  options.insecure_no_auth = true;  // a hand-made ServerContext carries no token
  server::JobStore store((dir / "jobs.db").string());
  server::EventHub hub(dir / "jobs");
  server::Scheduler scheduler(options, dir / "jobs", store, hub);  // never started
  server::ChuteServiceImpl service(options, dir / "jobs", store, hub, scheduler);
  v1::SubmitJobRequest req;
  req.set_request_id("r");
  *req.mutable_spec() = quick_spec();
  v1::SubmitJobResponse resp;
  grpc::ServerContext ctx;
  ASSERT_TRUE(service.SubmitJob(&ctx, &req, &resp).ok());
  EXPECT_EQ(resp.job().state(), v1::Job::QUEUED);
  service.set_draining();
  req.set_request_id("r2");
  EXPECT_EQ(service.SubmitJob(&ctx, &req, &resp).error_code(), grpc::StatusCode::UNAVAILABLE);
}

TEST(Options, FlagsAndAFlagsFileLaterFlagsWin) {
  TempDir dir;
  std::ofstream(dir / "chuted.flags") << "# comment\n--workers 3\n--listen=0.0.0.0:6000  # trailing comment\n";
  const auto o = server::parse_options(
      {"--config", (dir / "chuted.flags").string(), "--workers", "2", "--histogram-interval=0.5"});
  EXPECT_EQ(o.workers, 2);
  EXPECT_EQ(o.listen, "0.0.0.0:6000");
  EXPECT_EQ(o.histogram_interval_seconds, 0.5);
  EXPECT_EQ(o.threads_per_job, 1);
  EXPECT_THROW(server::parse_options({"--bogus"}), server::OptionsError);
  const auto limits = server::parse_options({"--max-queued-per-user", "20", "--max-running-per-user", "2",
                                             "--max-job-particle-steps", "2.5e9", "--max-spec-bytes", "4096",
                                             "--retention-hours", "0.5", "--unfetched-retention-hours", "0",
                                             "--min-free-disk-mb", "0", "--metrics-listen", "127.0.0.1:9464"});
  EXPECT_EQ(limits.max_queued_per_user, 20);
  EXPECT_EQ(limits.max_running_per_user, 2);
  EXPECT_EQ(limits.max_job_particle_steps, 2'500'000'000);
  EXPECT_EQ(limits.max_spec_bytes, 4096);
  EXPECT_EQ(limits.retention_hours, 0.5);
  EXPECT_EQ(limits.unfetched_retention_hours, 0.0);
  EXPECT_EQ(limits.min_free_disk_mb, 0);
  EXPECT_EQ(limits.metrics_listen, "127.0.0.1:9464");
  EXPECT_THROW(server::parse_options({"--max-job-particle-steps", "1.5"}), server::OptionsError);
  EXPECT_THROW(server::parse_options({"--retention-hours", "-1"}), server::OptionsError);
  EXPECT_THROW(server::parse_options({"--max-queued-per-user", "-1"}), server::OptionsError);
  EXPECT_THROW(server::parse_options({"--workers", "0"}), server::OptionsError);
  EXPECT_EQ(o.checkpoint_wall_minutes, 15.0);
  EXPECT_EQ(server::parse_options({"--checkpoint-wall-minutes", "0.5"}).checkpoint_wall_minutes, 0.5);
  EXPECT_THROW(server::parse_options({"--checkpoint-wall-minutes", "0"}), server::OptionsError);
  EXPECT_THROW(server::parse_options({"--config", (dir / "missing").string()}), server::OptionsError);
}

TEST(Options, UploadAndMemoryLimits) {
  const auto d = server::parse_options({});
  EXPECT_EQ(d.max_upload_mb, 64);
  // The default: half the physical memory, shared by the workers.
  const double physical_mb = static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGESIZE)) /
                             (1024.0 * 1024.0);
  EXPECT_NEAR(static_cast<double>(d.job_memory_limit_mb()), 0.5 * physical_mb, 1.0);
  EXPECT_NEAR(static_cast<double>(server::parse_options({"--workers", "4"}).job_memory_limit_mb()),
              0.125 * physical_mb, 1.0);
  const auto o = server::parse_options({"--max-upload-mb", "8", "--max-job-memory-mb", "2048"});
  EXPECT_EQ(o.max_upload_mb, 8);
  EXPECT_EQ(o.job_memory_limit_mb(), 2048);
  EXPECT_THROW(server::parse_options({"--max-upload-mb", "0"}), server::OptionsError);
  EXPECT_THROW(server::parse_options({"--max-upload-mb", "1025"}), server::OptionsError);
  EXPECT_THROW(server::parse_options({"--max-job-memory-mb", "0"}), server::OptionsError);
}

}  // namespace
}  // namespace chute
