#include "jobs/atomic_file.h"
#include "server/job_intake.h"

#include <google/protobuf/util/message_differencer.h>
#include <spdlog/spdlog.h>

#include <fcntl.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "core/validation_error.h"
#include "jobs/job_cost.h"
#include "jobs/job_memory.h"
#include "jobs/job_spec_json.h"
#include "jobs/spec_convert.h"
#include "jobs/sweep_grid.h"
#include "server/job_runner.h"
#include "server/service_errors.h"
#include "common/sha256.h"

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

void check_memory(const job::JobMemory& memory, const Options& options) {
  const double mb = memory.bytes / (1024.0 * 1024.0);
  const std::int64_t limit = options.job_memory_limit_mb();
  if (mb <= static_cast<double>(limit)) return;
  char text[320];
  std::snprintf(text, sizeof text,
                "the job needs an estimated %.0f MB of memory at its peak (%lld spheres, base included, and "
                "%lld depth slabs), above the limit of %lld MB (--max-job-memory-mb)",
                std::ceil(mb), static_cast<long long>(memory.spheres), static_cast<long long>(memory.slabs),
                static_cast<long long>(limit));
  throw LimitError(text);
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// `text` with every `from` replaced by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

constexpr const char* kIncomingDir = ".incoming";

// A sweep's request_id and each text of its grid.
constexpr std::size_t kMaxSweepFieldBytes = 256;

}  // namespace

StagedUpload::~StagedUpload() {
  std::error_code ignored;
  fs::remove(path, ignored);
}

JobIntake::JobIntake(const Options& options, const Authenticator& auth, fs::path jobs_dir, JobStore& store,
                     EventHub& hub, Scheduler& scheduler)
    : options_(options), auth_(auth), jobs_dir_(std::move(jobs_dir)), store_(store), hub_(hub), scheduler_(scheduler) {
  // Uploads of submits a crash cut short; their jobs (if stored) got them
  // linked already, or fail for want of them (see place_upload).
  std::error_code ignored;
  fs::remove_all(jobs_dir_ / kIncomingDir, ignored);
}

std::shared_ptr<const StagedUpload> JobIntake::stage_upload(const v1::DataFile& file) const {
  check_length("initial_state.name", file.name(), kMaxNameBytes);
  const auto size = static_cast<std::int64_t>(file.content().size());
  const std::int64_t limit = options_.max_upload_mb * 1024 * 1024;
  if (size > limit)
    throw LimitError("initial_state is " + std::to_string(size) + " bytes, above the limit of " +
                     std::to_string(limit) + " (--max-upload-mb " + std::to_string(options_.max_upload_mb) + ")");
  if (file.sha256_hex().empty())
    throw BadRequestError("initial_state.sha256_hex is required: the SHA-256 of initial_state.content");
  Sha256 digest;
  digest.update(file.content());
  const std::string actual = digest.hex();
  if (lower(file.sha256_hex()) != actual)
    throw BadRequestError("initial_state.sha256_hex is " + file.sha256_hex().substr(0, 64) +
                          " but the content's SHA-256 is " + actual +
                          ": the file changed or was damaged on the way; send it again");
  fs::create_directories(jobs_dir_ / kIncomingDir);
  std::string name = (jobs_dir_ / kIncomingDir / "upload-XXXXXX").string();
  const int fd = mkstemp(name.data());
  if (fd < 0) throw std::runtime_error(name + ": cannot create: " + std::strerror(errno));
  auto staged = std::make_shared<StagedUpload>();
  staged->path = name;
  staged->sha256_hex = actual;
  staged->name = file.name();
  const char* data = file.content().data();
  std::size_t left = file.content().size();
  bool ok = true;
  while (ok && left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) {
      data += n;
      left -= static_cast<std::size_t>(n);
    }
  }
  // On disk before the job that names it is: a crash must not leave a job
  // with half its initial state.
  ok = ok && ::fsync(fd) == 0;
  const int saved = errno;
  ::close(fd);
  if (!ok) throw std::runtime_error(name + ": cannot write: " + std::strerror(saved));
  return staged;
}

void JobIntake::place_upload(const PreparedJob& p, const std::string& id) const {
  const fs::path dest = jobs_dir_ / id / job::kInitialStateFile;
  const fs::path tmp = dest.string() + ".tmp";
  std::error_code ec;
  fs::remove(tmp, ec);
  // A link costs nothing, and one upload may serve several jobs.
  fs::create_hard_link(p.initial_state->path, tmp, ec);
  if (ec) fs::copy_file(p.initial_state->path, tmp, fs::copy_options::overwrite_existing);
  fs::rename(tmp, dest);
}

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

PreparedJob JobIntake::prepare(const Caller& caller, const v1::SubmitJobRequest& req,
                               const std::shared_ptr<const StagedUpload>& shared_upload) const {
  PreparedJob p;
  // First: the messages below quote them.
  check_length("request_id", req.request_id(), kMaxIdBytes);
  check_length("owner", req.owner(), kMaxIdBytes);
  // The owner is who the token says, never what the request claims
  // (except for an admin submitting on someone's behalf).
  p.owner = owner_for_submit(caller, req.owner());
  // An admin's typo would make a job nobody can see but admins, and give
  // a share of the workers to a user who does not exist.
  if (p.owner != caller.user && !auth_.knows_user(p.owner))
    throw BadRequestError("owner '" + p.owner +
                          "' is not a user of this chuted (no line of its token file names them): "
                          "name an existing user, or leave owner empty");
  if (draining_) throw DrainingError("chuted is shutting down; submit again later");
  if (req.request_id().empty()) throw BadRequestError("request_id is required");
  if (!req.has_spec()) throw BadRequestError("spec is required");
  // The admin's limits and the spec's validity before anything is stored.
  const auto spec_bytes = static_cast<std::int64_t>(req.spec().ByteSizeLong());
  if (spec_bytes > options_.max_spec_bytes)
    throw LimitError("spec is " + std::to_string(spec_bytes) + " bytes, above the limit of " +
                     std::to_string(options_.max_spec_bytes) + " (--max-spec-bytes)");
  check_length("spec.name", req.spec().name(), kMaxNameBytes);
  // A LAMMPS initial state comes with the request: the path in the spec is
  // the client's, which this daemon never opens.
  const bool names_file = req.spec().geometry().has_initial_state_lammps_data();
  const bool uploaded = shared_upload || req.has_initial_state();
  if (names_file && !uploaded)
    throw BadRequestError(
        "initial_state is required: spec.geometry.initial_state_lammps_data names a LAMMPS data file, whose "
        "content must be sent with the job (chuted does not open a client's path)");
  if (!names_file && uploaded)
    throw BadRequestError("initial_state is given but spec.geometry.initial_state_lammps_data is not set");
  v1::JobSpec spec = req.spec();
  if (names_file) {
    p.initial_state = shared_upload ? shared_upload : stage_upload(req.initial_state());
    spec.mutable_geometry()->set_initial_state_lammps_data(p.initial_state->path.string());
  }
  job::FilledJob filled;
  try {
    filled = job::fill_job(spec);
  } catch (const ValidationError& e) {
    if (!p.initial_state) throw;
    // Name the upload as the client knows it, not by where it lies here.
    const std::string here = p.initial_state->path.string();
    const std::string as_sent = "initial_state '" + p.initial_state->name + "'";
    throw ValidationError(e.field(), replaced(e.value(), here, as_sent), replaced(e.allowed(), here, as_sent));
  }
  p.spec = std::move(filled.spec);
  p.config = std::move(filled.config);
  check_cost(job::job_cost(p.config), options_);
  check_memory(job::job_memory(p.config), options_);
  check_free_disk();
  if (p.initial_state) p.spec.mutable_geometry()->set_initial_state_lammps_data(job::kInitialStateFile);
  p.spec_json = job::job_spec_to_json(p.spec);
  p.request_id = req.request_id();
  p.priority = req.priority();
  return p;
}

void JobIntake::check_retry(const Caller& caller, const JobStore::Inserted& inserted, const PreparedJob& p,
                            const std::string& where) const {
  if (inserted.created) return;
  const std::string& id = inserted.job.id();
  // A request_id is global: someone else's must not hand out their job
  // (nor tell whose it is: the same answer as a reuse of one's own).
  const bool others = !caller.admin && inserted.job.owner() != caller.user;
  // A retry must be the same request: a reused request_id with another
  // spec (or for another owner) would otherwise silently get a job that
  // is not the one asked for.
  const fs::path upload = jobs_dir_ / id / job::kInitialStateFile;
  bool upload_missing = false;
  bool same_upload = true;
  if (p.initial_state) {
    std::error_code ec;
    upload_missing = !fs::exists(upload, ec);
    same_upload = upload_missing || sha256_file(upload).sha256_hex == p.initial_state->sha256_hex;
  }
  if (others || inserted.job.owner() != p.owner || !same_upload ||
      !google::protobuf::util::MessageDifferencer::Equals(inserted.job.spec(), p.spec))
    throw ConflictError(where + "request_id '" + p.request_id +
                        "' was already used for a different job; use a new request_id");
  // The retry of a submit that a crash cut short between storing the job
  // and placing its upload completes it.
  if (upload_missing && inserted.job.state() == v1::Job::QUEUED) place_upload(p, id);
}

void JobIntake::announce(const v1::Job& job, const PreparedJob& p) {
  const std::string& id = job.id();
  fs::create_directories(jobs_dir_ / id);
  // Before the QUEUED event, after which a worker may start the job.
  if (p.initial_state) place_upload(p, id);
  job::write_file_atomically(jobs_dir_ / id / job::kSpecFile, p.spec_json);
  RunConfig config = p.config;
  if (p.initial_state) config.initial_state_path = (jobs_dir_ / id / job::kInitialStateFile).string();
  scheduler_.queued(id, std::move(config));
  // The workers claim a job only once this event is logged (Scheduler).
  scheduler_.lifecycle().submitted(id);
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

std::vector<v1::SubmitJobResponse> JobIntake::submit_all(const Caller& caller, const v1::SubmitJobsRequest& req) {
  if (req.jobs_size() == 0) throw BadRequestError("jobs: empty");
  if (static_cast<std::size_t>(req.jobs_size()) > job::kMaxSweepPoints)
    throw BadRequestError("jobs: " + std::to_string(req.jobs_size()) + " in one call, at most " +
                          std::to_string(job::kMaxSweepPoints));
  std::vector<PreparedJob> prepared;
  for (int i = 0; i < req.jobs_size(); ++i) {
    try {
      prepared.push_back(prepare(caller, req.jobs(i)));
    } catch (...) {
      std::throw_with_nested(ErrorAt("jobs[" + std::to_string(i) + "]"));
    }
  }
  return create_all(caller, prepared);
}

v1::Sweep JobIntake::submit_sweep(const Caller& caller, const v1::CreateSweepRequest& req) {
  if (req.request_id().empty()) throw BadRequestError("request_id is required");
  if (req.request_id().size() > kMaxSweepFieldBytes)
    throw BadRequestError("request_id: longer than " + std::to_string(kMaxSweepFieldBytes) + " bytes");
  if (!req.has_base_spec()) throw BadRequestError("base_spec is required");
  // The grid as sent, bounded before it is expanded.
  job::SweepGrid grid;
  grid.base = req.base_spec();
  std::size_t values = 0;
  const auto check_text = [](const char* what, const std::string& text) {
    if (text.size() > kMaxSweepFieldBytes)
      throw BadRequestError(std::string(what) + ": " + std::to_string(text.size()) + " bytes, at most " +
                            std::to_string(kMaxSweepFieldBytes));
  };
  for (const auto& a : req.axes()) {
    check_text("axes.field", a.field());
    grid.axes.push_back({a.field(), {}});
    for (const auto& v : a.values()) {
      check_text("axes.values", v);
      grid.axes.back().values.push_back(v);
      if (++values > job::kMaxSweepPoints)
        throw BadRequestError("axes: more than " + std::to_string(job::kMaxSweepPoints) + " values");
    }
  }
  for (const auto& f : req.point_fields()) {
    check_text("point_fields", f);
    grid.point_fields.push_back(f);
  }
  if (static_cast<std::size_t>(req.points_size()) > job::kMaxSweepPoints)
    throw BadRequestError("points: more than " + std::to_string(job::kMaxSweepPoints));
  for (const auto& p : req.points()) {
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
    one.set_request_id(req.request_id());  // the jobs get the sweep's own ids
    *one.mutable_spec() = points[i].spec;
    one.set_owner(req.owner());
    one.set_priority(req.priority());
    // The upload is checked and staged once, for the first point; the
    // others share it (each job's directory gets a link to it).
    const auto shared = prepared.empty() ? nullptr : prepared.front().initial_state;
    if (req.has_initial_state() && !shared) *one.mutable_initial_state() = req.initial_state();
    try {
      prepared.push_back(prepare(caller, one, shared));
    } catch (...) {
      std::throw_with_nested(ErrorAt(job::sweep_point_label(i, points.size(), points[i])));
    }
  }
  v1::Sweep def;
  def.set_owner(prepared.front().owner);
  def.set_name(req.base_spec().name());
  *def.mutable_base_spec() = req.base_spec();
  *def.mutable_axes() = req.axes();
  *def.mutable_point_fields() = req.point_fields();
  *def.mutable_points() = req.points();
  return create_sweep(caller, req.request_id(), def, prepared);
}

}  // namespace chute::server
