#include "server/job_intake.h"

#include <google/protobuf/util/message_differencer.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <fstream>

#include "server/job/job_cost.h"
#include "server/job/job_spec_json.h"
#include "server/job/spec_convert.h"
#include "server/job_runner.h"
#include "server/service_errors.h"

namespace chute::server {

namespace fs = std::filesystem;

namespace {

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

void check_cost(const job::JobCost& cost, const Options& options) {
  if (cost.particle_steps <= static_cast<double>(options.max_job_particle_steps)) return;
  char text[256];
  std::snprintf(text, sizeof text,
                "the job costs %.4g particle-steps (%lld flowing spheres x %lld steps), above the limit of "
                "%.4g (--max-job-particle-steps)",
                cost.particle_steps, static_cast<long long>(cost.flowing_particles),
                static_cast<long long>(cost.steps), static_cast<double>(options.max_job_particle_steps));
  throw LimitError(text);
}

}  // namespace

JobIntake::JobIntake(const Options& options, const Authenticator& auth, fs::path jobs_dir, JobStore& store,
                     EventHub& hub, Scheduler& scheduler)
    : options_(options), auth_(auth), jobs_dir_(std::move(jobs_dir)), store_(store), hub_(hub), scheduler_(scheduler) {}

void JobIntake::check_free_disk() const {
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

PreparedJob JobIntake::prepare(const Caller& caller, const v1::SubmitJobRequest& req) const {
  PreparedJob p;
  // The owner is who the token says, never what the request claims
  // (except for an admin submitting on someone's behalf).
  p.owner = owner_for_submit(caller, req.owner());
  if (draining_) throw DrainingError("chuted is shutting down; submit again later");
  if (req.request_id().empty()) throw BadRequestError("request_id is required");
  if (!req.has_spec()) throw BadRequestError("spec is required");
  // The admin's limits and the spec's validity before anything is stored.
  const auto spec_bytes = static_cast<std::int64_t>(req.spec().ByteSizeLong());
  if (spec_bytes > options_.max_spec_bytes)
    throw LimitError("spec is " + std::to_string(spec_bytes) + " bytes, above the limit of " +
                     std::to_string(options_.max_spec_bytes) + " (--max-spec-bytes)");
  check_length("request_id", req.request_id(), kMaxIdBytes);
  check_length("owner", req.owner(), kMaxIdBytes);
  check_length("spec.name", req.spec().name(), kMaxNameBytes);
  p.spec = job::filled_spec(req.spec());
  check_cost(job::job_cost(job::to_run_config(p.spec)), options_);
  check_free_disk();
  p.spec_json = job::job_spec_to_json(p.spec);
  p.request_id = req.request_id();
  p.priority = req.priority();
  return p;
}

void JobIntake::check_retry(const Caller& caller, const JobStore::Inserted& inserted, const PreparedJob& p,
                            const std::string& where) const {
  if (inserted.created) return;
  // A request_id is global: someone else's must not hand out their job.
  require_access(caller, inserted.job.owner(), where + "request_id " + p.request_id);
  // A retry must be the same request: a reused request_id with another
  // spec (or for another owner) would otherwise silently get a job that
  // is not the one asked for.
  if (inserted.job.owner() != p.owner || !google::protobuf::util::MessageDifferencer::Equals(inserted.job.spec(), p.spec))
    throw ConflictError(where + "request_id '" + p.request_id +
                        "' was already used for a different job; use a new request_id");
}

void JobIntake::announce(const v1::Job& job, const PreparedJob& p) {
  const std::string& id = job.id();
  fs::create_directories(jobs_dir_ / id);
  {
    std::ofstream out(jobs_dir_ / id / kJobSpecFile, std::ios::binary | std::ios::trunc);
    out << p.spec_json;
  }
  // The workers claim a job only once this event is logged (Scheduler).
  hub_.append_state(id, v1::Job::QUEUED, "submitted");
  if (job.sweep_id().empty())
    spdlog::info("job={} user={} queued (name '{}', priority {})", id, p.owner, p.spec.name(), p.priority);
  else
    spdlog::info("job={} user={} queued (name '{}', priority {}, sweep {})", id, p.owner, p.spec.name(), p.priority,
                 job.sweep_id());
}

v1::SubmitJobResponse JobIntake::create(const Caller& caller, const PreparedJob& p) {
  auto inserted = store_.insert(p.request_id, p.owner, p.spec.name(), p.spec_json, options_.queue_limit,
                                options_.max_queued_per_user, p.priority);
  check_retry(caller, inserted, p);
  if (inserted.created) {
    announce(inserted.job, p);
    scheduler_.wake();
  }
  inserted.job.set_last_seq(hub_.last_seq(inserted.job.id()));
  v1::SubmitJobResponse resp;
  *resp.mutable_job() = std::move(inserted.job);
  resp.set_created(inserted.created);
  return resp;
}

std::vector<v1::SubmitJobResponse> JobIntake::create_all(const Caller& caller, const std::vector<PreparedJob>& jobs) {
  std::vector<JobStore::NewJob> rows;
  for (const auto& p : jobs) rows.push_back({p.request_id, p.owner, p.spec.name(), p.spec_json, p.priority});
  // A retried request_id is checked inside the store's transaction, so
  // that a mismatch leaves none of the batch stored.
  auto inserted = store_.insert_all(rows, options_.queue_limit, options_.max_queued_per_user,
                                    [&](std::size_t i, const JobStore::Inserted& found) {
                                      check_retry(caller, found, jobs[i], "jobs[" + std::to_string(i) + "]: ");
                                    });
  std::vector<v1::SubmitJobResponse> out;
  for (std::size_t i = 0; i < inserted.size(); ++i) {
    if (inserted[i].created) announce(inserted[i].job, jobs[i]);
    inserted[i].job.set_last_seq(hub_.last_seq(inserted[i].job.id()));
    v1::SubmitJobResponse r;
    *r.mutable_job() = std::move(inserted[i].job);
    r.set_created(inserted[i].created);
    out.push_back(std::move(r));
  }
  scheduler_.wake();
  return out;
}

v1::Sweep JobIntake::create_sweep(const Caller& caller, const std::string& request_id, const v1::Sweep& def,
                                  const std::vector<PreparedJob>& jobs) {
  std::vector<JobStore::NewJob> rows;
  // The sweep's jobs get request_ids of its own id ("" here).
  for (const auto& p : jobs) rows.push_back({"", p.owner, p.spec.name(), p.spec_json, p.priority});
  auto inserted = store_.insert_sweep(request_id, def, rows, options_.queue_limit, options_.max_queued_per_user);
  if (!inserted.created) {
    // A retry: only its owner's (anyone else's is answered as a used
    // request_id, not with the sweep), and the same sweep.
    if ((!caller.admin && inserted.sweep.owner() != caller.user) || inserted.sweep.owner() != def.owner() ||
        inserted.sweep.jobs_size() != static_cast<int>(jobs.size()))
      throw ConflictError("request_id '" + request_id + "' was already used for a different sweep; use a new request_id");
    return std::move(inserted.sweep);
  }
  for (int i = 0; i < inserted.sweep.jobs_size(); ++i)
    announce(inserted.sweep.jobs(i), jobs[static_cast<std::size_t>(i)]);
  for (auto& j : *inserted.sweep.mutable_jobs()) j.set_last_seq(hub_.last_seq(j.id()));
  spdlog::info("sweep={} user={} created with {} jobs (name '{}')", inserted.sweep.id(), def.owner(),
               inserted.sweep.jobs_size(), def.name());
  scheduler_.wake();
  return std::move(inserted.sweep);
}

}  // namespace chute::server
