// chute.v1.ChuteService: a thin adapter from RPCs to the store, the event
// hub and the scheduler. Every method first asks the Authenticator who
// calls and then whether they may touch the job, and converts errors in
// one place (to_grpc_status).
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>

#include "chute/v1/chute_service.grpc.pb.h"
#include "server/authenticator.h"
#include "server/event_hub.h"
#include "server/job/job_cost.h"
#include "server/job_store.h"
#include "server/options.h"
#include "server/scheduler.h"

namespace chute::server {

class ChuteServiceImpl final : public v1::ChuteService::Service {
 public:
  // Builds the Authenticator from options (throws as it does).
  ChuteServiceImpl(const Options& options, std::filesystem::path jobs_dir, JobStore& store, EventHub& hub,
                   Scheduler& scheduler);

  Authenticator& authenticator() { return auth_; }

  // From now on SubmitJob answers UNAVAILABLE and watch streams end.
  void set_draining() { draining_ = true; }

  grpc::Status SubmitJob(grpc::ServerContext*, const v1::SubmitJobRequest*, v1::SubmitJobResponse*) override;
  grpc::Status GetJob(grpc::ServerContext*, const v1::GetJobRequest*, v1::Job*) override;
  grpc::Status ListJobs(grpc::ServerContext*, const v1::ListJobsRequest*, v1::ListJobsResponse*) override;
  grpc::Status CancelJob(grpc::ServerContext*, const v1::CancelJobRequest*, v1::Job*) override;
  grpc::Status ExtendJob(grpc::ServerContext*, const v1::ExtendJobRequest*, v1::Job*) override;
  grpc::Status WatchJob(grpc::ServerContext*, const v1::WatchJobRequest*,
                        grpc::ServerWriter<v1::WatchJobResponse>*) override;
  grpc::Status FetchResults(grpc::ServerContext*, const v1::FetchResultsRequest*,
                            grpc::ServerWriter<v1::ResultChunk>*) override;

 private:
  v1::Job find(const std::string& id);
  // find(), then PermissionError unless the caller may act on the job.
  v1::Job find_for(const Caller& caller, const std::string& id);
  // Throw LimitError naming the limit and the job's figure.
  void check_cost(const job::JobCost& cost) const;
  void check_free_disk() const;
  // The store records a job's end first, its terminal event follows by
  // moments; a crash in between leaves a finished job whose events never
  // end (and its watchers waiting for ever). For a `job` finished in the
  // store, waits up to `wait` for the event, then logs it from the store.
  void ensure_terminal_event(const v1::Job& job, std::chrono::milliseconds wait);

  const Options& options_;
  Authenticator auth_;
  std::filesystem::path jobs_dir_;
  JobStore& store_;
  EventHub& hub_;
  Scheduler& scheduler_;
  std::atomic<bool> draining_{false};
};

}  // namespace chute::server
