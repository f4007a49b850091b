// The service's sweeps and batches: SubmitJobs (all or none), CreateSweep,
// GetSweep, ListSweeps, CancelSweep. Every job of a batch or sweep passes
// the same checks as SubmitJob before any is created, and all are created
// in one transaction (JobIntake::submit_all, submit_sweep).
#include <spdlog/spdlog.h>

#include "server/chute_service.h"
#include "server/job_intake.h"
#include "server/grpc_status.h"
#include "server/service_errors.h"

namespace chute::server {

grpc::Status ChuteServiceImpl::SubmitJobs(grpc::ServerContext* ctx, const v1::SubmitJobsRequest* req,
                                          v1::SubmitJobsResponse* resp) {
  return guarded([&] {
    for (auto& r : intake_.submit_all(auth_.authenticate(*ctx), *req)) *resp->add_jobs() = std::move(r);
    return grpc::Status::OK;
  });
}

grpc::Status ChuteServiceImpl::CreateSweep(grpc::ServerContext* ctx, const v1::CreateSweepRequest* req,
                                           v1::Sweep* resp) {
  return guarded([&] {
    *resp = intake_.submit_sweep(auth_.authenticate(*ctx), *req);
    return grpc::Status::OK;
  });
}

v1::Sweep ChuteServiceImpl::find_sweep_for(const Caller& caller, const std::string& id) {
  if (id.empty()) throw BadRequestError("sweep_id is required");
  auto sweep = store_.get_sweep(id);
  // Another user's sweep is answered as one that does not exist, so that
  // ids cannot be probed.
  if (!sweep || (!caller.admin && sweep->owner() != caller.user)) throw NotFoundError("no sweep " + id);
  std::optional<std::map<std::string, QueuePlace>> forecast;  // one for the sweep
  for (auto& j : *sweep->mutable_jobs()) {
    j.set_last_seq(hub_.last_seq(j.id()));
    add_queue_place(j, forecast);
  }
  return *sweep;
}

grpc::Status ChuteServiceImpl::GetSweep(grpc::ServerContext* ctx, const v1::GetSweepRequest* req, v1::Sweep* resp) {
  return guarded([&] {
    *resp = find_sweep_for(auth_.authenticate(*ctx), req->sweep_id());
    return grpc::Status::OK;
  });
}

grpc::Status ChuteServiceImpl::ListSweeps(grpc::ServerContext* ctx, const v1::ListSweepsRequest* req,
                                          v1::ListSweepsResponse* resp) {
  return guarded([&] {
    const std::string owner = owner_for_list(auth_.authenticate(*ctx), req->owner());
    for (auto& s : store_.list_sweeps(owner)) *resp->add_sweeps() = std::move(s);
    return grpc::Status::OK;
  });
}

grpc::Status ChuteServiceImpl::CancelSweep(grpc::ServerContext* ctx, const v1::CancelSweepRequest* req,
                                           v1::Sweep* resp) {
  return guarded([&] {
    const Caller caller = auth_.authenticate(*ctx);
    const v1::Sweep sweep = find_sweep_for(caller, req->sweep_id());
    const int cancelled = scheduler_.cancel_unfinished({sweep.jobs().begin(), sweep.jobs().end()});
    spdlog::info("sweep={} user={} cancel: {} unfinished jobs", sweep.id(), caller.user, cancelled);
    *resp = find_sweep_for(caller, req->sweep_id());
    return grpc::Status::OK;
  });
}

}  // namespace chute::server
