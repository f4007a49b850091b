// chuted's Prometheus endpoint (--metrics-listen), scraped over real HTTP:
// the figures match what the test did (jobs by state, queue depth per
// owner, RPCs by method and code, the run and wait histograms).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "tests/chuted_harness.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;

// "name{labels} value" lines of an exposition, by "name{labels}".
std::map<std::string, double> samples(const std::string& body) {
  std::map<std::string, double> out;
  std::istringstream lines(body);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto space = line.rfind(' ');
    out[line.substr(0, space)] = std::stod(line.substr(space + 1));
  }
  return out;
}

double value(const std::map<std::string, double>& s, const std::string& key) {
  const auto it = s.find(key);
  EXPECT_NE(it, s.end()) << "no sample " << key;
  return it == s.end() ? -1 : it->second;
}

TEST(ChutedMetrics, ScrapeCountsJobsByStateQueueDepthAndRpcsByCode) {
  TempDir dir;
  Chuted d(dir.path(), {"--workers", "1", "--metrics-listen", "127.0.0.1:0"});
  std::string address;
  std::ifstream(dir / "metrics.addr") >> address;
  ASSERT_FALSE(address.empty());

  // Two jobs succeed, one blows up, then one runs (slow) while alice has
  // two queued behind it, one of which is cancelled.
  v1::Job ok1, ok2, bad, slow, queued, cancelled;
  ASSERT_TRUE(submit_as(d.stub(), quick_spec(), "bob", &ok1).ok());
  ASSERT_TRUE(submit_as(d.stub(), quick_spec(), "bob", &ok2).ok());
  ASSERT_TRUE(submit_as(d.stub(), blow_up_spec(), "bob", &bad).ok());
  ASSERT_EQ(wait_terminal(d.stub(), ok1.id()).state(), v1::Job::SUCCEEDED);
  ASSERT_EQ(wait_terminal(d.stub(), ok2.id()).state(), v1::Job::SUCCEEDED);
  ASSERT_EQ(wait_terminal(d.stub(), bad.id()).state(), v1::Job::FAILED);
  ASSERT_TRUE(submit_as(d.stub(), slow_spec(), "alice", &slow).ok());
  ASSERT_TRUE(submit_as(d.stub(), slow_spec(), "alice", &queued).ok());
  ASSERT_TRUE(submit_as(d.stub(), slow_spec(), "alice", &cancelled).ok());
  {
    v1::CancelJobRequest req;
    req.set_job_id(cancelled.id());
    v1::Job job;
    auto ctx = deadline_context();
    ASSERT_TRUE(d.stub().CancelJob(ctx.get(), req, &job).ok());
  }
  ASSERT_TRUE(eventually([&] {
    v1::GetJobRequest req;
    req.set_job_id(slow.id());
    v1::Job job;
    auto ctx = deadline_context();
    return d.stub().GetJob(ctx.get(), req, &job).ok() && job.state() == v1::Job::RUNNING &&
           job.live().progress().step() > 0;
  }));
  // Refused calls: a bad spec, two unknown ids.
  auto bad_spec = quick_spec();
  bad_spec.mutable_contact()->set_restitution(1.5);
  EXPECT_EQ(submit_as(d.stub(), bad_spec, "bob", nullptr).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  for (int i = 0; i < 2; ++i) {
    v1::GetJobRequest req;
    req.set_job_id("jnope");
    v1::Job job;
    auto ctx = deadline_context();
    EXPECT_EQ(d.stub().GetJob(ctx.get(), req, &job).error_code(), grpc::StatusCode::NOT_FOUND);
  }

  const std::string response = http_get(address, "/metrics");
  ASSERT_EQ(response.rfind("HTTP/1.0 200 OK\r\n", 0), 0u) << response.substr(0, 200);
  EXPECT_NE(response.find("Content-Type: text/plain; version=0.0.4"), std::string::npos);
  const std::string body = response.substr(response.find("\r\n\r\n") + 4);
  for (const char* family : {"chuted_jobs gauge", "chuted_queue_depth gauge", "chuted_job_run_seconds histogram",
                             "chuted_job_wait_seconds histogram", "chuted_rpcs_total counter",
                             "chuted_job_steps_per_second gauge", "chuted_steps_total counter",
                             "chuted_job_transitions_total counter"})
    EXPECT_NE(body.find(std::string("# TYPE ") + family), std::string::npos) << family;
  const auto s = samples(body);

  EXPECT_EQ(value(s, "chuted_jobs{state=\"SUCCEEDED\"}"), 2);
  EXPECT_EQ(value(s, "chuted_jobs{state=\"FAILED\"}"), 1);
  EXPECT_EQ(value(s, "chuted_jobs{state=\"CANCELLED\"}"), 1);
  EXPECT_EQ(value(s, "chuted_jobs{state=\"RUNNING\"}"), 1);
  EXPECT_EQ(value(s, "chuted_jobs{state=\"QUEUED\"}"), 1);
  EXPECT_EQ(value(s, "chuted_queue_depth{user=\"alice\"}"), 1);
  EXPECT_EQ(s.count("chuted_queue_depth{user=\"bob\"}"), 0u);
  EXPECT_EQ(value(s, "chuted_running_jobs{user=\"alice\"}"), 1);

  const std::string rpc = "chuted_rpcs_total{service=\"chute.v1.ChuteService\",method=";
  EXPECT_EQ(value(s, rpc + "\"SubmitJob\",code=\"OK\"}"), 6);
  EXPECT_EQ(value(s, rpc + "\"SubmitJob\",code=\"INVALID_ARGUMENT\"}"), 1);
  EXPECT_EQ(value(s, rpc + "\"CancelJob\",code=\"OK\"}"), 1);
  EXPECT_EQ(value(s, rpc + "\"GetJob\",code=\"NOT_FOUND\"}"), 2);
  EXPECT_GE(value(s, rpc + "\"GetJob\",code=\"OK\"}"), 4);  // the polls of wait_terminal and eventually

  // Four jobs started (two quick, the blown-up one, the slow one); three
  // runs ended, two of them SUCCEEDED.
  EXPECT_EQ(value(s, "chuted_job_wait_seconds_count"), 4);
  EXPECT_EQ(value(s, "chuted_job_wait_seconds_bucket{le=\"+Inf\"}"), 4);
  EXPECT_EQ(value(s, "chuted_job_run_seconds_count{state=\"SUCCEEDED\"}"), 2);
  EXPECT_EQ(value(s, "chuted_job_run_seconds_bucket{state=\"SUCCEEDED\",le=\"+Inf\"}"), 2);
  EXPECT_EQ(value(s, "chuted_job_run_seconds_count{state=\"FAILED\"}"), 1);
  EXPECT_GT(value(s, "chuted_job_run_seconds_sum{state=\"SUCCEEDED\"}"), 0);
  EXPECT_GT(value(s, "chuted_job_steps_per_second{job=\"" + slow.id() + "\",user=\"alice\"}"), 0);
  EXPECT_GT(value(s, "chuted_steps_total"), 0);
  // Each state change once, as the lifecycle's table names it.
  const std::string moved = "chuted_job_transitions_total{from=";
  EXPECT_EQ(value(s, moved + "\"NONE\",to=\"QUEUED\"}"), 6);
  EXPECT_EQ(value(s, moved + "\"QUEUED\",to=\"RUNNING\"}"), 4);
  EXPECT_EQ(value(s, moved + "\"RUNNING\",to=\"SUCCEEDED\"}"), 2);
  EXPECT_EQ(value(s, moved + "\"RUNNING\",to=\"FAILED\"}"), 1);
  EXPECT_EQ(value(s, moved + "\"QUEUED\",to=\"CANCELLED\"}"), 1);
  EXPECT_EQ(s.count(moved + "\"RUNNING\",to=\"CANCELLED\"}"), 0u);

  EXPECT_EQ(http_get(address, "/other").rfind("HTTP/1.0 404", 0), 0u);
}

}  // namespace
}  // namespace chute
