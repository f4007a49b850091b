// chuted end to end over gRPC: the real daemon on a free loopback port with
// a temporary data directory.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include "core/results_file.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/chuted_harness.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

// Many events even from a job of a fraction of a second.
const std::vector<std::string> kFastEvents = {"--progress-interval", "0.01", "--histogram-interval", "0.02"};

TEST(Chuted, HealthServing) {
  TempDir dir;
  Chuted d(dir.path());
  EXPECT_TRUE(serving(d.channel()));
}

TEST(Chuted, BadSpecIsInvalidArgumentNamingTheField) {
  TempDir dir;
  Chuted d(dir.path());
  auto spec = quick_spec();
  spec.mutable_contact()->set_restitution(1.5);
  auto status = submit(d.stub(), spec, nullptr);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("contact.restitution"), std::string::npos) << status.error_message();

  spec = quick_spec();
  spec.mutable_geometry()->clear_flowing_particles();
  status = submit(d.stub(), spec, nullptr);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("geometry.flowing_particles"), std::string::npos) << status.error_message();

  v1::SubmitJobRequest no_id;
  *no_id.mutable_spec() = quick_spec();
  v1::SubmitJobResponse resp;
  auto ctx = deadline_context();
  status = d.stub().SubmitJob(ctx.get(), no_id, &resp);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("request_id"), std::string::npos);
}

TEST(Chuted, UnknownIdIsNotFound) {
  TempDir dir;
  Chuted d(dir.path());
  grpc::Status status;
  get_job(d.stub(), "jnope", &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  {
    v1::CancelJobRequest req;
    req.set_job_id("jnope");
    v1::Job job;
    auto ctx = deadline_context();
    EXPECT_EQ(d.stub().CancelJob(ctx.get(), req, &job).error_code(), grpc::StatusCode::NOT_FOUND);
  }
  watch_all(d.stub(), "jnope", 0, 10, &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(fetch_results(d.stub(), "jnope", 10).status.error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST(Chuted, RepeatedRequestIdReturnsTheSameJob) {
  TempDir dir;
  Chuted d(dir.path());
  v1::Job a, b;
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &a, "same-request").ok());
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &b, "same-request").ok());
  EXPECT_EQ(a.id(), b.id());
  v1::ListJobsRequest req;
  v1::ListJobsResponse resp;
  auto ctx = deadline_context();
  ASSERT_TRUE(d.stub().ListJobs(ctx.get(), req, &resp).ok());
  EXPECT_EQ(resp.jobs_size(), 1);
}

TEST(Chuted, RequestIdReusedForAnotherSpecIsAlreadyExists) {
  TempDir dir;
  Chuted d(dir.path());
  v1::Job a;
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &a, "reused").ok());
  auto other = quick_spec();
  other.set_angle_deg(a.spec().angle_deg() + 1.0);
  const auto status = submit(d.stub(), other, nullptr, "reused");
  EXPECT_EQ(status.error_code(), grpc::StatusCode::ALREADY_EXISTS) << status.error_message();
  EXPECT_NE(status.error_message().find("reused"), std::string::npos) << status.error_message();
  // The first job is untouched and still the only one.
  v1::ListJobsRequest req;
  v1::ListJobsResponse resp;
  auto ctx = deadline_context();
  ASSERT_TRUE(d.stub().ListJobs(ctx.get(), req, &resp).ok());
  ASSERT_EQ(resp.jobs_size(), 1);
  EXPECT_EQ(resp.jobs(0).id(), a.id());
  EXPECT_EQ(get_job(d.stub(), a.id()).spec().angle_deg(), a.spec().angle_deg());
}

TEST(Chuted, ListJobsPagesAndFilters) {
  TempDir dir;
  Chuted d(dir.path(), {"--workers", "1"});
  std::vector<std::string> ids;
  for (int i = 0; i < 5; ++i) {
    v1::SubmitJobRequest req;
    req.set_request_id("list-" + std::to_string(i));
    req.set_owner(i % 2 ? "bob" : "alice");
    *req.mutable_spec() = slow_spec();
    v1::SubmitJobResponse resp;
    auto ctx = deadline_context();
    ASSERT_TRUE(d.stub().SubmitJob(ctx.get(), req, &resp).ok());
    ids.push_back(resp.job().id());
  }
  // Pages of two, oldest first, every job once.
  std::vector<std::string> seen;
  v1::ListJobsRequest req;
  req.set_page_size(2);
  for (int pages = 0;; ++pages) {
    ASSERT_LT(pages, 10);
    v1::ListJobsResponse resp;
    auto ctx = deadline_context();
    ASSERT_TRUE(d.stub().ListJobs(ctx.get(), req, &resp).ok());
    EXPECT_LE(resp.jobs_size(), 2);
    for (const auto& j : resp.jobs()) seen.push_back(j.id());
    if (resp.next_page_token().empty()) break;
    req.set_page_token(resp.next_page_token());
  }
  EXPECT_EQ(seen, ids);

  v1::ListJobsRequest by_owner;
  by_owner.set_owner("bob");
  v1::ListJobsResponse resp;
  auto ctx = deadline_context();
  ASSERT_TRUE(d.stub().ListJobs(ctx.get(), by_owner, &resp).ok());
  ASSERT_EQ(resp.jobs_size(), 2);
  EXPECT_EQ(resp.jobs(0).id(), ids[1]);

  ASSERT_TRUE(eventually([&] { return get_job(d.stub(), ids[0]).state() == v1::Job::RUNNING; }));
  v1::ListJobsRequest queued;
  queued.add_states(v1::Job::QUEUED);
  resp.Clear();
  auto ctx2 = deadline_context();
  ASSERT_TRUE(d.stub().ListJobs(ctx2.get(), queued, &resp).ok());
  EXPECT_EQ(resp.jobs_size(), 4);

  v1::ListJobsRequest bad;
  bad.set_page_token("not-a-token");
  auto ctx3 = deadline_context();
  EXPECT_EQ(d.stub().ListJobs(ctx3.get(), bad, &resp).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST(Chuted, SubmitWatchFetchWithChecksums) {
  TempDir dir;
  Chuted d(dir / "data", kFastEvents);
  v1::Job job;
  ASSERT_TRUE(submit(d.stub(), settled_spec(), &job).ok());
  const auto messages = watch_all(d.stub(), job.id());
  ASSERT_FALSE(messages.empty());
  ASSERT_TRUE(messages.front().has_snapshot());
  EXPECT_EQ(messages.front().snapshot().id(), job.id());
  std::int64_t seq = 0;
  int progress = 0, omega = 0, histogram = 0, logs = 0;
  int live_bins = 0;
  std::int64_t last_live_count = 0;
  for (std::size_t i = 1; i < messages.size(); ++i) {
    ASSERT_TRUE(messages[i].has_event());
    const auto& e = messages[i].event();
    EXPECT_EQ(e.seq(), seq + 1) << "events are numbered without gaps";
    seq = e.seq();
    progress += e.has_progress();
    omega += e.has_omega();
    histogram += e.has_histogram();
    logs += e.has_log();
    // Live histograms carry the bins so far, normalised like the final ones
    // (a density over log tau_c* bins: sum density * width = 1 over all
    // bulk contacts, of which these bins hold all the non-empty ones).
    if (e.has_histogram() && !e.histogram().final() && e.histogram().density_size() > 0) {
      const auto& h = e.histogram();
      ASSERT_EQ(h.edges_size(), h.density_size() + 1);
      double mass = 0.0;
      for (int b = 0; b < h.density_size(); ++b) mass += h.density(b) * (h.edges(b + 1) - h.edges(b));
      // (Below 1 only by contacts shorter than the first log edge, 1e-2 t_col.)
      EXPECT_GT(mass, 0.99);
      EXPECT_LE(mass, 1.0 + 1e-9);
      EXPECT_GE(h.count(), last_live_count) << "completed contacts only grow";
      last_live_count = h.count();
      ++live_bins;
    }
    if (e.has_omega()) {
      // Never NaN or infinite: a fit that cannot separate the two terms
      // says so and reports zeros.
      const auto& o = e.omega();
      if (o.fit_ok()) {
        EXPECT_GT(o.kappa(), 0.0);
        EXPECT_TRUE(std::isfinite(o.kappa_err()) && o.kappa_err() > 0.0) << o.kappa_err();
        EXPECT_TRUE(std::isfinite(o.beta_err()) && o.beta_err() > 0.0) << o.beta_err();
        EXPECT_TRUE(std::isfinite(o.omega_mid_block_err()) && o.omega_mid_block_err() >= 0.0)
            << o.omega_mid_block_err();
      } else {
        EXPECT_EQ(o.kappa(), 0.0);
        EXPECT_EQ(o.kappa_err(), 0.0);
        EXPECT_EQ(o.beta_err(), 0.0);
        EXPECT_EQ(o.omega_mid_block_err(), 0.0);
      }
    }
  }
  EXPECT_GE(live_bins, 1) << "histogram bins are streamed while the job runs";
  ASSERT_TRUE(messages.back().event().has_state());
  EXPECT_EQ(messages.back().event().state().state(), v1::Job::SUCCEEDED);
  EXPECT_GT(progress, 2);
  EXPECT_GE(omega, 2);  // live ones and the final one
  EXPECT_GE(histogram, 2);
  EXPECT_GE(logs, 1);

  // GetJob carries the latest live statistics.
  const v1::Job done = get_job(d.stub(), job.id());
  EXPECT_EQ(done.state(), v1::Job::SUCCEEDED);
  EXPECT_TRUE(done.live().omega().final());
  EXPECT_GT(done.live().histogram().edges_size(), 1);
  EXPECT_EQ(done.last_seq(), seq);

  Fetched fetch = fetch_results(d.stub(), job.id());
  ASSERT_TRUE(fetch.status.ok());
  EXPECT_TRUE(fetch.problems.empty()) << testing::PrintToString(fetch.problems);  // offsets, sizes, digests
  std::map<std::string, std::string>& data = fetch.data;
  ASSERT_EQ(data.size(), 4u);
  for (const char* name : {"spec.json", "results.h5", "events.jsonl", "final_state.h5"})
    ASSERT_TRUE(data.count(name)) << name;
  const fs::path copy = dir / "results.h5";
  std::ofstream(copy, std::ios::binary) << data["results.h5"];
  const RunResults r = read_results_file(copy.string());
  EXPECT_FALSE(r.interrupted);
  EXPECT_GT(r.steps_sample, 0);
}

TEST(Chuted, FetchOfUnfinishedJobIsFailedPrecondition) {
  TempDir dir;
  Chuted d(dir.path());
  v1::Job job;
  ASSERT_TRUE(submit(d.stub(), slow_spec(), &job).ok());
  EXPECT_EQ(fetch_results(d.stub(), job.id(), 10).status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
}

TEST(Chuted, FullQueueIsResourceExhausted) {
  TempDir dir;
  Chuted d(dir.path(), {"--queue-limit", "1"});
  v1::Job running, queued;
  ASSERT_TRUE(submit(d.stub(), slow_spec(), &running).ok());
  ASSERT_TRUE(eventually([&] { return get_job(d.stub(), running.id()).state() == v1::Job::RUNNING; }));
  ASSERT_TRUE(submit(d.stub(), slow_spec(), &queued).ok());
  EXPECT_EQ(submit(d.stub(), slow_spec(), nullptr).error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
}

TEST(Chuted, CancelQueuedAndRunning) {
  TempDir dir;
  Chuted d(dir.path(), kFastEvents);
  v1::Job running, queued;
  ASSERT_TRUE(submit(d.stub(), slow_spec(), &running).ok());
  ASSERT_TRUE(submit(d.stub(), slow_spec(), &queued).ok());
  ASSERT_TRUE(eventually([&] { return get_job(d.stub(), running.id()).state() == v1::Job::RUNNING; }));

  for (const auto* job : {&queued, &running}) {
    v1::CancelJobRequest req;
    req.set_job_id(job->id());
    v1::Job after;
    auto ctx = deadline_context();
    ASSERT_TRUE(d.stub().CancelJob(ctx.get(), req, &after).ok());
  }
  for (const auto* job : {&queued, &running}) {
    const auto messages = watch_all(d.stub(), job->id(), 0, 60);
    ASSERT_GE(messages.size(), 2u);
    ASSERT_TRUE(messages.back().event().has_state());
    EXPECT_EQ(messages.back().event().state().state(), v1::Job::CANCELLED);
    EXPECT_FALSE(messages.back().event().state().reason().empty());
    // Nothing after the terminal event, ever.
    const std::int64_t last = messages.back().event().seq();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    EXPECT_EQ(get_job(d.stub(), job->id()).last_seq(), last);
    const auto again = watch_all(d.stub(), job->id(), last, 10);
    ASSERT_EQ(again.size(), 1u);  // the snapshot only
    EXPECT_EQ(again[0].snapshot().state(), v1::Job::CANCELLED);
  }
  // The worker is free again: a new job runs to the end.
  v1::Job next;
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &next).ok());
  EXPECT_EQ(wait_terminal(d.stub(), next.id()).state(), v1::Job::SUCCEEDED);
}

TEST(Chuted, WatcherResumingWithAfterSeqSeesNoGapNoDuplicate) {
  TempDir dir;
  Chuted d(dir.path(), kFastEvents);
  v1::Job job;
  ASSERT_TRUE(submit(d.stub(), settled_spec(), &job).ok());
  std::vector<std::int64_t> seqs;
  std::int64_t after = 0;
  bool ended = false;
  // Disconnect after every 3 events and resume from the last one seen.
  for (int round = 0; round < 10000 && !ended; ++round) {
    auto ctx = deadline_context(60);
    v1::WatchJobRequest req;
    req.set_job_id(job.id());
    req.set_after_seq(after);
    auto reader = d.stub().WatchJob(ctx.get(), req);
    v1::WatchJobResponse msg;
    int got = 0;
    while (reader->Read(&msg)) {
      if (!msg.has_event()) continue;
      seqs.push_back(msg.event().seq());
      after = msg.event().seq();
      if (msg.event().has_state() && msg.event().state().state() == v1::Job::SUCCEEDED) ended = true;
      if (++got == 3) break;
    }
    ctx->TryCancel();
    reader->Finish();
  }
  ASSERT_TRUE(ended);
  for (std::size_t i = 0; i < seqs.size(); ++i) ASSERT_EQ(seqs[i], static_cast<std::int64_t>(i) + 1);
}

// A watcher that stops reading for a while: the job runs on, and when the
// watcher reads again it gets every event but superseded progress samples,
// in order, ending with the terminal one.
TEST(Chuted, SlowWatcherMissesOnlySupersededProgress) {
  TempDir dir;
  Chuted d(dir.path(), {"--progress-interval", "0.002", "--histogram-interval", "0.05"});
  v1::Job job;
  ASSERT_TRUE(submit(d.stub(), slow_spec(2.0), &job).ok());
  // A small flow-control window, so that the daemon's writes to this
  // watcher stall while it does not read.
  grpc::ChannelArguments args;
  args.SetInt("grpc.http2.lookahead_bytes", 1024);
  args.SetInt("grpc.http2.bdp_probe", 0);
  auto slow_stub = v1::ChuteService::NewStub(
      grpc::CreateCustomChannel(d.address(), grpc::InsecureChannelCredentials(), args));
  auto ctx = deadline_context(120);
  v1::WatchJobRequest req;
  req.set_job_id(job.id());
  auto reader = slow_stub->WatchJob(ctx.get(), req);
  v1::WatchJobResponse msg;
  ASSERT_TRUE(reader->Read(&msg));
  ASSERT_TRUE(msg.has_snapshot());
  std::this_thread::sleep_for(std::chrono::seconds(2));
  std::vector<v1::JobEvent> got;
  while (reader->Read(&msg)) got.push_back(msg.event());
  ASSERT_TRUE(reader->Finish().ok());
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.back().state().state(), v1::Job::SUCCEEDED);
  for (std::size_t i = 1; i < got.size(); ++i) ASSERT_GT(got[i].seq(), got[i - 1].seq());
  // Everything but progress arrived: compare with the full log.
  const auto all = watch_all(d.stub(), job.id(), 0, 60);
  std::set<std::int64_t> seen;
  for (const auto& e : got) seen.insert(e.seq());
  int skipped = 0;
  for (const auto& m : all) {
    if (!m.has_event()) continue;
    if (!seen.count(m.event().seq())) {
      EXPECT_TRUE(m.event().has_progress()) << "only progress may be skipped, seq " << m.event().seq();
      ++skipped;
    }
  }
  RecordProperty("skipped_progress_events", skipped);
  EXPECT_GT(skipped, 0) << "the stalled watcher was sent every progress sample";
}

TEST(Chuted, TwentyClientsSubmitAndWatchAtOnce) {
  TempDir dir;
  Chuted d(dir.path(), {"--workers", "2"});
  constexpr int kClients = 20;
  std::atomic<int> succeeded{0}, saw_terminal{0};
  std::vector<std::thread> clients;
  for (int c = 0; c < kClients; ++c) {
    clients.emplace_back([&, c] {
      // Each client its own channel, as separate users would have.
      auto channel = grpc::CreateChannel(d.address(), grpc::InsecureChannelCredentials());
      auto stub = v1::ChuteService::NewStub(channel);
      auto spec = quick_spec();
      spec.set_name("client-" + std::to_string(c));
      v1::Job job;
      if (!submit(*stub, spec, &job).ok()) return;
      const auto messages = watch_all(*stub, job.id(), 0, 240);
      if (!messages.empty() && messages.back().has_event() && messages.back().event().has_state()) {
        ++saw_terminal;
        if (messages.back().event().state().state() == v1::Job::SUCCEEDED) ++succeeded;
      }
    });
  }
  for (auto& t : clients) t.join();
  EXPECT_EQ(saw_terminal.load(), kClients);
  EXPECT_EQ(succeeded.load(), kClients);
}

}  // namespace
}  // namespace chute
