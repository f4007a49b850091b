#include "server/chute_service.h"

#include <fstream>

#include "server/grpc_status.h"
#include "jobs/job_dir.h"
#include "server/job_runner.h"
#include "server/service_errors.h"
#include "common/sha256.h"

namespace chute::server {

namespace fs = std::filesystem;

namespace {
// Progress samples a live watcher may have waiting before it gets only the
// newest (16 s worth at the default interval).
constexpr int kMaxProgressBacklog = 32;

// ListJobsRequest.states, each a state a job can be in: a number no state
// has (the wire carries any) would otherwise match nothing and answer an
// empty OK, as if there were no such jobs.
std::vector<v1::Job::State> list_states(const v1::ListJobsRequest& req) {
  std::vector<v1::Job::State> states;
  for (int k = 0; k < req.states_size(); ++k) {
    const int s = req.states(k);
    if (!v1::Job::State_IsValid(s) || s == v1::Job::STATE_UNSPECIFIED) {
      std::string allowed;
      for (int v = v1::Job::State_MIN + 1; v <= v1::Job::State_MAX; ++v)
        if (v1::Job::State_IsValid(v)) allowed += (allowed.empty() ? "" : ", ") + state_name(static_cast<v1::Job::State>(v));
      throw BadRequestError("states[" + std::to_string(k) + "] = " + std::to_string(s) +
                            " is not a job state: allowed " + allowed);
    }
    states.push_back(static_cast<v1::Job::State>(s));
  }
  return states;
}

// Streams DIR/NAME in chunks, the first with its size and SHA-256; false
// when the client has gone.
bool send_file(const fs::path& dir, const char* name, grpc::ServerWriter<v1::ResultChunk>& writer) {
  const fs::path path = dir / name;
  const FileDigest digest = sha256_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot read");
  constexpr std::size_t kChunk = 64 * 1024;
  std::string buffer(kChunk, '\0');
  std::int64_t offset = 0;
  bool first = true;
  // The digest covers exactly `digest.size` bytes; an empty file still
  // gets one chunk with its name.
  while (first || offset < digest.size) {
    const auto want = static_cast<std::streamsize>(
        std::min<std::int64_t>(static_cast<std::int64_t>(kChunk), digest.size - offset));
    in.read(buffer.data(), want);
    if (in.gcount() != want) throw std::runtime_error(path.string() + ": changed while read");
    v1::ResultChunk chunk;
    chunk.set_file_name(name);
    chunk.set_offset(offset);
    chunk.set_data(buffer.data(), static_cast<std::size_t>(want));
    if (first) {
      chunk.set_file_size(digest.size);
      chunk.set_sha256_hex(digest.sha256_hex);
    }
    first = false;
    offset += want;
    if (!writer.Write(chunk)) return false;
  }
  return true;
}

}  // namespace

ChuteServiceImpl::ChuteServiceImpl(const Options& options, fs::path jobs_dir, JobStore& store, EventHub& hub,
                                   Scheduler& scheduler)
    : options_(options),
      auth_(options),
      jobs_dir_(std::move(jobs_dir)),
      store_(store),
      hub_(hub),
      scheduler_(scheduler),
      intake_(options, auth_, jobs_dir_, store, hub, scheduler) {}

v1::Job ChuteServiceImpl::find(const std::string& id) {
  if (id.empty()) throw BadRequestError("job_id is required");
  auto job = store_.get(id);
  if (!job) throw NotFoundError(not_found_message("job " + id));
  job->set_last_seq(hub_.last_seq(id));
  std::optional<std::map<std::string, QueuePlace>> forecast;
  add_queue_place(*job, forecast);
  return *job;
}

void ChuteServiceImpl::add_queue_place(v1::Job& job, std::optional<std::map<std::string, QueuePlace>>& forecast) {
  if (job.state() == v1::Job::RUNNING && job.live().has_progress()) {
    job.set_eta_seconds(std::max(0.0, job.live().progress().eta_seconds()));
  } else if (job.state() == v1::Job::QUEUED) {
    if (!forecast) forecast = scheduler_.forecast();
    if (const auto it = forecast->find(job.id()); it != forecast->end()) {
      job.set_queue_position(it->second.position);
      job.set_eta_seconds(std::max(0.0, it->second.eta_seconds));
    }
  }
}

v1::Job ChuteServiceImpl::find_for(const Caller& caller, const std::string& id) {
  v1::Job job = find(id);
  require_access(caller, job.owner(), "job " + id);
  return job;
}

grpc::Status ChuteServiceImpl::SubmitJob(grpc::ServerContext* ctx, const v1::SubmitJobRequest* req,
                                         v1::SubmitJobResponse* resp) {
  return guarded([&] {
    *resp = intake_.submit(auth_.authenticate(*ctx), *req);
    return grpc::Status::OK;
  });
}

grpc::Status ChuteServiceImpl::GetJob(grpc::ServerContext* ctx, const v1::GetJobRequest* req, v1::Job* resp) {
  return guarded([&] {
    *resp = find_for(auth_.authenticate(*ctx), req->job_id());
    return grpc::Status::OK;
  });
}

grpc::Status ChuteServiceImpl::ListJobs(grpc::ServerContext* ctx, const v1::ListJobsRequest* req,
                                        v1::ListJobsResponse* resp) {
  return guarded([&] {
    const std::string owner = owner_for_list(auth_.authenticate(*ctx), req->owner());
    const std::vector<v1::Job::State> states = list_states(*req);
    auto page = store_.list(states, owner, req->page_token(), req->page_size(), req->sweep_id());
    std::optional<std::map<std::string, QueuePlace>> forecast;  // one for the page
    for (auto& j : page.jobs) {
      add_queue_place(j, forecast);
      *resp->add_jobs() = std::move(j);
    }
    resp->set_next_page_token(page.next_token);
    return grpc::Status::OK;
  });
}

grpc::Status ChuteServiceImpl::CancelJob(grpc::ServerContext* ctx, const v1::CancelJobRequest* req, v1::Job* resp) {
  return guarded([&] {
    (void)find_for(auth_.authenticate(*ctx), req->job_id());
    *resp = scheduler_.cancel(req->job_id());
    resp->set_last_seq(hub_.last_seq(req->job_id()));
    return grpc::Status::OK;
  });
}

grpc::Status ChuteServiceImpl::ExtendJob(grpc::ServerContext* ctx, const v1::ExtendJobRequest* req, v1::Job* resp) {
  return guarded([&] {
    (void)find_for(auth_.authenticate(*ctx), req->job_id());
    *resp = scheduler_.extend(req->job_id(), req->sample_tau());
    resp->set_last_seq(hub_.last_seq(req->job_id()));
    return grpc::Status::OK;
  });
}

grpc::Status ChuteServiceImpl::WatchJob(grpc::ServerContext* ctx, const v1::WatchJobRequest* req,
                                        grpc::ServerWriter<v1::WatchJobResponse>* writer) {
  return guarded([&] {
    const std::string& id = req->job_id();
    v1::WatchJobResponse first;
    *first.mutable_snapshot() = find_for(auth_.authenticate(*ctx), id);
    // What existed when the watcher came is replayed in full (so a watcher
    // resuming with after_seq misses nothing); after that, a watcher that
    // has fallen behind the live job gets only the newest of the progress
    // samples that piled up while its writes were in flight.
    const std::int64_t replay_until = first.snapshot().last_seq();
    if (!writer->Write(first)) return grpc::Status::OK;
    // Its events went with its files.
    if (first.snapshot().removed_time_unix_ms() > 0) return grpc::Status::OK;
    // A finished job's events end, even after a crash between the two.
    scheduler_.lifecycle().await_terminal_event(first.snapshot(), std::chrono::seconds(1));
    std::int64_t after = std::max<std::int64_t>(req->after_seq(), 0);
    for (;;) {
      if (ctx->IsCancelled()) throw CallCancelledError("the watcher went away");
      auto batch = hub_.read(id, after, std::chrono::milliseconds(250));
      std::int64_t newest_progress = 0;
      int live_progress = 0;
      for (const auto& e : batch.events)
        if (e.has_progress() && e.seq() > replay_until) {
          ++live_progress;
          newest_progress = e.seq();
        }
      const bool coalesce = live_progress > kMaxProgressBacklog;
      for (auto& e : batch.events) {
        after = e.seq();
        if (coalesce && e.has_progress() && e.seq() > replay_until && e.seq() != newest_progress) continue;
        v1::WatchJobResponse r;
        *r.mutable_event() = std::move(e);
        if (!writer->Write(r)) return grpc::Status::OK;
      }
      if (batch.ended) return grpc::Status::OK;
      if (draining_ && batch.events.empty())
        throw DrainingError("chuted is shutting down; watch again later");
    }
  });
}

grpc::Status ChuteServiceImpl::FetchResults(grpc::ServerContext* ctx, const v1::FetchResultsRequest* req,
                                            grpc::ServerWriter<v1::ResultChunk>* writer) {
  return guarded([&] {
    const v1::Job job = find_for(auth_.authenticate(*ctx), req->job_id());
    if (job.state() != v1::Job::SUCCEEDED)
      throw PreconditionError("job " + job.id() + " is " + state_name(job.state()) +
                              "; results exist once it has SUCCEEDED");
    if (job.removed_time_unix_ms() > 0)
      throw NotFoundError("the results of job " + job.id() +
                          " were removed after the retention time (--retention-hours, "
                          "--unfetched-retention-hours)");
    // So that events.jsonl is complete.
    scheduler_.lifecycle().await_terminal_event(job, std::chrono::seconds(5));
    const fs::path dir = jobs_dir_ / job.id();
    for (const auto& file : job::kFetchableFiles) {
      std::error_code ec;
      if (file.kept != job::Kept::kAlways && !fs::is_regular_file(dir / file.name, ec)) continue;
      if (!send_file(dir, file.name, *writer)) return grpc::Status::OK;  // the client went away
    }
    // Every file went out: the retention time after a fetch starts now.
    store_.mark_fetched(job.id());
    return grpc::Status::OK;
  });
}

grpc::Status ChuteServiceImpl::GetServerStatus(grpc::ServerContext* ctx, const v1::GetServerStatusRequest*,
                                               v1::ServerStatus* resp) {
  return guarded([&] {
    // Any user may see how busy the daemon is, but only with a valid token.
    (void)auth_.authenticate(*ctx);
    resp->set_version(CHUTE_VERSION);
    resp->set_workers(options_.workers);
    const auto running = store_.count_by_owner(v1::Job::RUNNING);
    const auto queued = store_.count_by_owner(v1::Job::QUEUED);
    std::map<std::string, v1::ServerStatus::OwnerLoad> owners;
    for (const auto& [owner, n] : running) {
      owners[owner].set_running(n);
      resp->set_running(resp->running() + n);
    }
    for (const auto& [owner, n] : queued) {
      owners[owner].set_queued(n);
      resp->set_queued(resp->queued() + n);
    }
    for (auto& [owner, load] : owners) {
      load.set_owner(owner);
      *resp->add_owners() = std::move(load);
    }
    return grpc::Status::OK;
  });
}

}  // namespace chute::server
