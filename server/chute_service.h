// chute.v1.ChuteService: a thin adapter from RPCs to the store, the event
// hub and the scheduler. Every method first asks the Authenticator who
// calls and then whether they may touch the job, and converts errors in
// one place (to_grpc_status).
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>
#include <map>
#include <optional>

#include "chute/v1/chute_service.grpc.pb.h"
#include "server/authenticator.h"
#include "server/event_hub.h"
#include "server/job_intake.h"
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
  void set_draining() {
    draining_ = true;
    intake_.set_draining();
  }

  grpc::Status SubmitJob(grpc::ServerContext*, const v1::SubmitJobRequest*, v1::SubmitJobResponse*) override;
  grpc::Status GetJob(grpc::ServerContext*, const v1::GetJobRequest*, v1::Job*) override;
  grpc::Status ListJobs(grpc::ServerContext*, const v1::ListJobsRequest*, v1::ListJobsResponse*) override;
  grpc::Status CancelJob(grpc::ServerContext*, const v1::CancelJobRequest*, v1::Job*) override;
  grpc::Status ExtendJob(grpc::ServerContext*, const v1::ExtendJobRequest*, v1::Job*) override;
  grpc::Status WatchJob(grpc::ServerContext*, const v1::WatchJobRequest*,
                        grpc::ServerWriter<v1::WatchJobResponse>*) override;
  grpc::Status FetchResults(grpc::ServerContext*, const v1::FetchResultsRequest*,
                            grpc::ServerWriter<v1::ResultChunk>*) override;
  // Sweeps and batches (sweep_service.cc).
  grpc::Status SubmitJobs(grpc::ServerContext*, const v1::SubmitJobsRequest*, v1::SubmitJobsResponse*) override;
  grpc::Status CreateSweep(grpc::ServerContext*, const v1::CreateSweepRequest*, v1::Sweep*) override;
  grpc::Status GetSweep(grpc::ServerContext*, const v1::GetSweepRequest*, v1::Sweep*) override;
  grpc::Status ListSweeps(grpc::ServerContext*, const v1::ListSweepsRequest*, v1::ListSweepsResponse*) override;
  grpc::Status CancelSweep(grpc::ServerContext*, const v1::CancelSweepRequest*, v1::Sweep*) override;
  grpc::Status GetServerStatus(grpc::ServerContext*, const v1::GetServerStatusRequest*,
                               v1::ServerStatus*) override;

 private:
  // GetSweep's lookup: NOT_FOUND for none and for another user's.
  v1::Sweep find_sweep_for(const Caller& caller, const std::string& id);

  v1::Job find(const std::string& id);
  // Fills queue_position and eta_seconds of queued and running jobs, from
  // `forecast` (Scheduler::forecast(), made on the first queued job when
  // absent).
  void add_queue_place(v1::Job& job, std::optional<std::map<std::string, QueuePlace>>& forecast);
  // find(), then PermissionError unless the caller may act on the job.
  v1::Job find_for(const Caller& caller, const std::string& id);

  const Options& options_;
  Authenticator auth_;
  std::filesystem::path jobs_dir_;
  JobStore& store_;
  EventHub& hub_;
  Scheduler& scheduler_;
  // SubmitJob's policy (and any batch submit's).
  JobIntake intake_;
  std::atomic<bool> draining_{false};
};

}  // namespace chute::server
