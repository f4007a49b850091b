// The daemon's figures for Prometheus: what only the daemon sees as it
// happens (RPCs by method and code, job run and wait times, the stepping
// rate of running jobs) is counted here; what the store knows (jobs by
// state, queue depth per owner) is read from it at each scrape. render()
// writes the text exposition format 0.0.4. Thread-safe.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "chute/v1/chute_service.pb.h"

namespace chute::server {

class Metrics {
 public:
  Metrics();

  // `method` as gRPC names it, "/chute.v1.ChuteService/SubmitJob".
  void count_rpc(const std::string& method, const std::string& code);
  // A job's first start, `seconds` after it was submitted.
  void observe_wait(double seconds);
  // A worker's run of a job ended (finished, failed, cancelled or stopped
  // by a drain) after `seconds`.
  void observe_run(v1::Job::State ended_as, double seconds);
  // The latest progress of a running job; `steps_done` since the last call
  // adds to chuted_steps_total.
  void job_progress(const std::string& job_id, const std::string& owner, double steps_per_second,
                    std::int64_t steps_done);
  void job_stopped(const std::string& job_id);
  // A job went `from` -> `to` (JobLifecycle; STATE_UNSPECIFIED: submitted).
  void count_transition(v1::Job::State from, v1::Job::State to);
  // chuted_job_transitions_total{from, to} so far.
  std::uint64_t transitions(v1::Job::State from, v1::Job::State to) const;

  // What the store says at the time of the scrape.
  struct StoreFigures {
    std::map<v1::Job::State, int> jobs_by_state;
    std::map<std::string, int> queued_by_owner;
    std::map<std::string, int> running_by_owner;
    double free_disk_bytes = -1;  // < 0: unknown
  };
  std::string render(const StoreFigures& store) const;

 private:
  struct Histogram {
    explicit Histogram(std::vector<double> upper_bounds);
    void observe(double x);
    std::vector<double> bounds;
    std::vector<std::uint64_t> counts;  // per bucket, not cumulative; one more for +Inf
    double sum = 0.0;
    std::uint64_t count = 0;
  };
  struct Rate {
    std::string owner;
    double steps_per_second = 0.0;
  };

  mutable std::mutex mutex_;
  std::map<std::pair<std::string, std::string>, std::uint64_t> rpcs_;  // (method, code)
  Histogram wait_;
  std::map<v1::Job::State, Histogram> run_;
  std::map<std::string, Rate> rates_;  // running jobs
  std::uint64_t steps_total_ = 0;
  std::map<std::pair<v1::Job::State, v1::Job::State>, std::uint64_t> transitions_;
};

// The name Prometheus clients expect for a gRPC status code ("OK",
// "RESOURCE_EXHAUSTED", ...).
std::string status_code_name(int code);

}  // namespace chute::server
