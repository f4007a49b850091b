// The service's sweeps and batches: SubmitJobs (all or none), CreateSweep,
// GetSweep, ListSweeps, CancelSweep. Every job of a batch or sweep passes
// the same admit() as SubmitJob before any is created, and all are created
// in one transaction.
#include <spdlog/spdlog.h>

#include "server/chute_service.h"
#include "server/job_intake.h"
#include "server/grpc_status.h"
#include "jobs/sweep_grid.h"
#include "server/service_errors.h"

namespace chute::server {

namespace {

// The error being handled, through the one mapping, with where it happened
// (which job of the batch, which point of the sweep) in front.
grpc::Status failed_at(const std::string& where) {
  const grpc::Status s = to_grpc_status(std::current_exception());
  return {s.error_code(), where + ": " + s.error_message()};
}

constexpr std::size_t kMaxFieldBytes = 256;

}  // namespace

grpc::Status ChuteServiceImpl::SubmitJobs(grpc::ServerContext* ctx, const v1::SubmitJobsRequest* req,
                                          v1::SubmitJobsResponse* resp) {
  return guarded([&] {
    const Caller caller = auth_.authenticate(*ctx);
    if (req->jobs_size() == 0) throw BadRequestError("jobs: empty");
    if (static_cast<std::size_t>(req->jobs_size()) > job::kMaxSweepPoints)
      throw BadRequestError("jobs: " + std::to_string(req->jobs_size()) + " in one call, at most " +
                            std::to_string(job::kMaxSweepPoints));
    std::vector<PreparedJob> prepared;
    for (int i = 0; i < req->jobs_size(); ++i) {
      try {
        prepared.push_back(intake_.prepare(caller, req->jobs(i)));
      } catch (...) {
        return failed_at("jobs[" + std::to_string(i) + "]");
      }
    }
    for (auto& r : intake_.create_all(caller, prepared)) *resp->add_jobs() = std::move(r);
    return grpc::Status::OK;
  });
}

grpc::Status ChuteServiceImpl::CreateSweep(grpc::ServerContext* ctx, const v1::CreateSweepRequest* req,
                                           v1::Sweep* resp) {
  return guarded([&] {
    const Caller caller = auth_.authenticate(*ctx);
    if (req->request_id().empty()) throw BadRequestError("request_id is required");
    if (req->request_id().size() > kMaxFieldBytes)
      throw BadRequestError("request_id: longer than " + std::to_string(kMaxFieldBytes) + " bytes");
    if (!req->has_base_spec()) throw BadRequestError("base_spec is required");
    // The grid as sent, bounded before it is expanded.
    job::SweepGrid grid;
    grid.base = req->base_spec();
    std::size_t values = 0;
    const auto check_text = [](const char* what, const std::string& text) {
      if (text.size() > kMaxFieldBytes)
        throw BadRequestError(std::string(what) + ": " + std::to_string(text.size()) + " bytes, at most " +
                              std::to_string(kMaxFieldBytes));
    };
    for (const auto& a : req->axes()) {
      check_text("axes.field", a.field());
      grid.axes.push_back({a.field(), {}});
      for (const auto& v : a.values()) {
        check_text("axes.values", v);
        grid.axes.back().values.push_back(v);
        if (++values > job::kMaxSweepPoints)
          throw BadRequestError("axes: more than " + std::to_string(job::kMaxSweepPoints) + " values");
      }
    }
    for (const auto& f : req->point_fields()) {
      check_text("point_fields", f);
      grid.point_fields.push_back(f);
    }
    if (static_cast<std::size_t>(req->points_size()) > job::kMaxSweepPoints)
      throw BadRequestError("points: more than " + std::to_string(job::kMaxSweepPoints));
    for (const auto& p : req->points()) {
      grid.points.emplace_back();
      for (const auto& v : p.values()) {
        check_text("points.values", v);
        grid.points.back().push_back(v);
      }
    }
    const auto points = job::expand_sweep(grid);  // SweepGridError, SweepPointError
    // Every point passes what a SubmitJob of it would, before any is made.
    std::vector<PreparedJob> prepared;
    for (std::size_t i = 0; i < points.size(); ++i) {
      v1::SubmitJobRequest one;
      one.set_request_id(req->request_id());  // the jobs get the sweep's own ids
      *one.mutable_spec() = points[i].spec;
      one.set_owner(req->owner());
      one.set_priority(req->priority());
      // The upload is checked and staged once, for the first point; the
      // others share it (each job's directory gets a link to it).
      const auto shared = prepared.empty() ? nullptr : prepared.front().initial_state;
      if (req->has_initial_state() && !shared) *one.mutable_initial_state() = req->initial_state();
      try {
        prepared.push_back(intake_.prepare(caller, one, shared));
      } catch (...) {
        return failed_at(job::sweep_point_label(i, points.size(), points[i]));
      }
    }
    v1::Sweep def;
    def.set_owner(prepared.front().owner);
    def.set_name(req->base_spec().name());
    *def.mutable_base_spec() = req->base_spec();
    *def.mutable_axes() = req->axes();
    *def.mutable_point_fields() = req->point_fields();
    *def.mutable_points() = req->points();
    *resp = intake_.create_sweep(caller, req->request_id(), def, prepared);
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
    // The queued first, so that a worker a cancelled job frees does not
    // start one of them meanwhile (it would be cancelled too, but run a
    // step first).
    int cancelled = 0;
    for (const bool running : {false, true})
      for (const auto& j : sweep.jobs())
        if (!is_terminal(j.state()) && (j.state() == v1::Job::RUNNING) == running) {
          (void)scheduler_.cancel(j.id());
          ++cancelled;
        }
    spdlog::info("sweep={} user={} cancel: {} unfinished jobs", sweep.id(), caller.user, cancelled);
    *resp = find_sweep_for(caller, req->sweep_id());
    return grpc::Status::OK;
  });
}

}  // namespace chute::server
