#include "server/chute_service.h"

#include <google/protobuf/util/message_differencer.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <fstream>

#include "server/grpc_status.h"
#include "server/job/job_cost.h"
#include "server/job/job_spec_json.h"
#include "server/job/spec_convert.h"
#include "server/job_runner.h"
#include "server/service_errors.h"
#include "server/sha256.h"

namespace chute::server {

namespace fs = std::filesystem;

namespace {
// Progress samples a live watcher may have waiting before it gets only the
// newest (16 s worth at the default interval).
constexpr int kMaxProgressBacklog = 32;

// The longest request_id, owner and spec.name. Every job of a ListJobs page
// carries them, and a full page (1000 jobs) must stay well under gRPC's
// 4 MB message limit, else a few huge ones would break ListJobs for all.
constexpr std::size_t kMaxIdBytes = 256;
constexpr std::size_t kMaxNameBytes = 1024;

void check_length(const char* field, const std::string& value, std::size_t max) {
  if (value.size() > max)
    throw BadRequestError(std::string(field) + " is " + std::to_string(value.size()) +
                          " bytes long: allowed at most " + std::to_string(max));
}
}  // namespace

ChuteServiceImpl::ChuteServiceImpl(const Options& options, fs::path jobs_dir, JobStore& store, EventHub& hub,
                                   Scheduler& scheduler)
    : options_(options),
      auth_(options),
      jobs_dir_(std::move(jobs_dir)),
      store_(store),
      hub_(hub),
      scheduler_(scheduler) {}

v1::Job ChuteServiceImpl::find(const std::string& id) {
  if (id.empty()) throw BadRequestError("job_id is required");
  auto job = store_.get(id);
  if (!job) throw NotFoundError("no job " + id);
  job->set_last_seq(hub_.last_seq(id));
  return *job;
}

v1::Job ChuteServiceImpl::find_for(const Caller& caller, const std::string& id) {
  v1::Job job = find(id);
  require_access(caller, job.owner(), "job " + id);
  return job;
}

void ChuteServiceImpl::check_cost(const job::JobCost& cost) const {
  if (cost.particle_steps <= static_cast<double>(options_.max_job_particle_steps)) return;
  char text[256];
  std::snprintf(text, sizeof text,
                "the job costs %.4g particle-steps (%lld flowing spheres x %lld steps), above the limit of "
                "%.4g (--max-job-particle-steps)",
                cost.particle_steps, static_cast<long long>(cost.flowing_particles),
                static_cast<long long>(cost.steps), static_cast<double>(options_.max_job_particle_steps));
  throw LimitError(text);
}

void ChuteServiceImpl::check_free_disk() const {
  if (options_.min_free_disk_mb <= 0) return;
  // The jobs directory, or the nearest parent that exists yet.
  fs::path where = jobs_dir_;
  while (where.has_parent_path() && where != where.parent_path() && !fs::exists(where)) where = where.parent_path();
  std::error_code ec;
  const auto space = fs::space(where, ec);
  if (ec) throw std::runtime_error(jobs_dir_.string() + ": cannot tell the free disk space: " + ec.message());
  const auto free_mb = static_cast<std::int64_t>(space.available / (1024 * 1024));
  if (free_mb < options_.min_free_disk_mb)
    throw LimitError("the data directory's disk has " + std::to_string(free_mb) + " MB free, under the limit of " +
                     std::to_string(options_.min_free_disk_mb) +
                     " MB (--min-free-disk-mb); no new jobs until space is freed");
}

void ChuteServiceImpl::ensure_terminal_event(const v1::Job& job, std::chrono::milliseconds wait) {
  if (!is_terminal(job.state())) return;
  const auto until = std::chrono::steady_clock::now() + wait;
  while (!hub_.read(job.id(), hub_.last_seq(job.id()), std::chrono::milliseconds(100)).ended)
    if (std::chrono::steady_clock::now() >= until) {
      // Appending after the terminal event is a no-op, so a worker that
      // was only slow loses nothing.
      spdlog::warn("job {}: {} without its terminal event (a crash came in between); logging it", job.id(),
                   state_name(job.state()));
      hub_.append_state(job.id(), job.state(), job.reason());
      return;
    }
}

grpc::Status ChuteServiceImpl::SubmitJob(grpc::ServerContext* ctx, const v1::SubmitJobRequest* req,
                                         v1::SubmitJobResponse* resp) {
  return guarded([&] {
    const Caller caller = auth_.authenticate(*ctx);
    // The owner is who the token says, never what the request claims
    // (except for an admin submitting on someone's behalf).
    const std::string owner = owner_for_submit(caller, req->owner());
    if (draining_) throw DrainingError("chuted is shutting down; submit again later");
    if (req->request_id().empty()) throw BadRequestError("request_id is required");
    if (!req->has_spec()) throw BadRequestError("spec is required");
    // The admin's limits and the spec's validity before anything is stored.
    const auto spec_bytes = static_cast<std::int64_t>(req->spec().ByteSizeLong());
    if (spec_bytes > options_.max_spec_bytes)
      throw LimitError("spec is " + std::to_string(spec_bytes) + " bytes, above the limit of " +
                       std::to_string(options_.max_spec_bytes) + " (--max-spec-bytes)");
    check_length("request_id", req->request_id(), kMaxIdBytes);
    check_length("owner", req->owner(), kMaxIdBytes);
    check_length("spec.name", req->spec().name(), kMaxNameBytes);
    const v1::JobSpec filled = job::filled_spec(req->spec());
    check_cost(job::job_cost(job::to_run_config(filled)));
    check_free_disk();
    const std::string spec_json = job::job_spec_to_json(filled);
    auto inserted = store_.insert(req->request_id(), owner, filled.name(), spec_json, options_.queue_limit,
                                  options_.max_queued_per_user, req->priority());
    const std::string& id = inserted.job.id();
    // A request_id is global: someone else's must not hand out their job.
    if (!inserted.created) require_access(caller, inserted.job.owner(), "request_id " + req->request_id());
    // A retry must be the same request: a reused request_id with another
    // spec (or for another owner) would otherwise silently get a job that
    // is not the one asked for.
    if (!inserted.created && (inserted.job.owner() != owner ||
                              !google::protobuf::util::MessageDifferencer::Equals(inserted.job.spec(), filled)))
      throw ConflictError("request_id '" + req->request_id() +
                          "' was already used for a different job; use a new request_id");
    if (inserted.created) {
      fs::create_directories(jobs_dir_ / id);
      {
        std::ofstream out(jobs_dir_ / id / kJobSpecFile, std::ios::binary | std::ios::trunc);
        out << spec_json;
      }
      hub_.append_state(id, v1::Job::QUEUED, "submitted");
      spdlog::info("job={} user={} queued (name '{}', priority {})", id, owner, filled.name(), req->priority());
      scheduler_.wake();
    }
    inserted.job.set_last_seq(hub_.last_seq(id));
    *resp->mutable_job() = std::move(inserted.job);
    resp->set_created(inserted.created);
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
    std::vector<v1::Job::State> states;
    for (int s : req->states()) states.push_back(static_cast<v1::Job::State>(s));
    auto page = store_.list(states, owner, req->page_token(), req->page_size());
    for (auto& j : page.jobs) *resp->add_jobs() = std::move(j);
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
    ensure_terminal_event(first.snapshot(), std::chrono::seconds(1));
    std::int64_t after = std::max<std::int64_t>(req->after_seq(), 0);
    for (;;) {
      if (ctx->IsCancelled()) return grpc::Status::CANCELLED;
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
        return grpc::Status(grpc::StatusCode::UNAVAILABLE, "chuted is shutting down; watch again later");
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
    ensure_terminal_event(job, std::chrono::seconds(5));
    const fs::path dir = jobs_dir_ / job.id();
    for (const char* name : {kJobSpecFile, kJobResultsFile, kEventsFileName}) {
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
        if (!writer->Write(chunk)) return grpc::Status::OK;
      }
    }
    // Every file went out: the retention time after a fetch starts now.
    store_.mark_fetched(job.id());
    return grpc::Status::OK;
  });
}

}  // namespace chute::server
