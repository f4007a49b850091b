#include "server/metrics.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "server/job_store.h"

namespace chute::server {

namespace {

// Seconds: a tiny test job up to a day-long production run.
const std::vector<double> kTimeBuckets = {0.1, 0.5, 1, 5, 15, 60, 300, 900, 3600, 14400, 43200, 86400};

// Label values are free text (owners); the format escapes these three.
std::string escape(const std::string& v) {
  std::string out;
  for (char c : v) {
    if (c == '\\') out += "\\\\";
    else if (c == '"') out += "\\\"";
    else if (c == '\n') out += "\\n";
    else out += c;
  }
  return out;
}

std::string number(double x) {
  if (std::isinf(x)) return x > 0 ? "+Inf" : "-Inf";
  // The shortest of %.15g and %.17g that reads back as x (0.1, not
  // 0.10000000000000001).
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.15g", x);
  if (std::strtod(buf, nullptr) != x) std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

void header(std::ostringstream& o, const char* name, const char* type, const char* help) {
  o << "# HELP " << name << " " << help << "\n# TYPE " << name << " " << type << "\n";
}

}  // namespace

std::string status_code_name(int code) {
  static const char* const kNames[] = {"OK",
                                       "CANCELLED",
                                       "UNKNOWN",
                                       "INVALID_ARGUMENT",
                                       "DEADLINE_EXCEEDED",
                                       "NOT_FOUND",
                                       "ALREADY_EXISTS",
                                       "PERMISSION_DENIED",
                                       "RESOURCE_EXHAUSTED",
                                       "FAILED_PRECONDITION",
                                       "ABORTED",
                                       "OUT_OF_RANGE",
                                       "UNIMPLEMENTED",
                                       "INTERNAL",
                                       "UNAVAILABLE",
                                       "DATA_LOSS",
                                       "UNAUTHENTICATED"};
  if (code >= 0 && code < static_cast<int>(std::size(kNames))) return kNames[code];
  return std::to_string(code);
}

Metrics::Histogram::Histogram(std::vector<double> upper_bounds)
    : bounds(std::move(upper_bounds)), counts(bounds.size() + 1, 0) {}

void Metrics::Histogram::observe(double x) {
  std::size_t k = 0;
  while (k < bounds.size() && x > bounds[k]) ++k;
  ++counts[k];
  sum += x;
  ++count;
}

Metrics::Metrics() : wait_(kTimeBuckets) {
  for (auto s : {v1::Job::SUCCEEDED, v1::Job::FAILED, v1::Job::CANCELLED, v1::Job::QUEUED})
    run_.emplace(s, Histogram(kTimeBuckets));
}

void Metrics::count_rpc(const std::string& method, const std::string& code) {
  std::lock_guard lock(mutex_);
  ++rpcs_[{method, code}];
}

void Metrics::observe_wait(double seconds) {
  std::lock_guard lock(mutex_);
  wait_.observe(seconds);
}

void Metrics::observe_run(v1::Job::State ended_as, double seconds) {
  std::lock_guard lock(mutex_);
  auto it = run_.find(ended_as);
  if (it == run_.end()) it = run_.emplace(ended_as, Histogram(kTimeBuckets)).first;
  it->second.observe(seconds);
}

void Metrics::job_progress(const std::string& job_id, const std::string& owner, double steps_per_second,
                           std::int64_t steps_done) {
  std::lock_guard lock(mutex_);
  rates_[job_id] = {owner, steps_per_second};
  if (steps_done > 0) steps_total_ += static_cast<std::uint64_t>(steps_done);
}

void Metrics::job_stopped(const std::string& job_id) {
  std::lock_guard lock(mutex_);
  rates_.erase(job_id);
}

void Metrics::count_transition(v1::Job::State from, v1::Job::State to) {
  std::lock_guard lock(mutex_);
  ++transitions_[{from, to}];
}

std::uint64_t Metrics::transitions(v1::Job::State from, v1::Job::State to) const {
  std::lock_guard lock(mutex_);
  const auto it = transitions_.find({from, to});
  return it == transitions_.end() ? 0 : it->second;
}

std::string Metrics::render(const StoreFigures& store) const {
  std::ostringstream o;
  header(o, "chuted_jobs", "gauge", "Jobs in the store by state.");
  for (auto s : {v1::Job::QUEUED, v1::Job::RUNNING, v1::Job::SUCCEEDED, v1::Job::FAILED, v1::Job::CANCELLED}) {
    const auto it = store.jobs_by_state.find(s);
    o << "chuted_jobs{state=\"" << state_name(s) << "\"} " << (it == store.jobs_by_state.end() ? 0 : it->second)
      << "\n";
  }
  header(o, "chuted_queue_depth", "gauge", "Queued jobs by owner (owners with none are left out).");
  for (const auto& [owner, n] : store.queued_by_owner)
    o << "chuted_queue_depth{user=\"" << escape(owner) << "\"} " << n << "\n";
  header(o, "chuted_running_jobs", "gauge", "Running jobs by owner (owners with none are left out).");
  for (const auto& [owner, n] : store.running_by_owner)
    o << "chuted_running_jobs{user=\"" << escape(owner) << "\"} " << n << "\n";
  if (store.free_disk_bytes >= 0) {
    header(o, "chuted_free_disk_bytes", "gauge", "Free space of the data directory's file system.");
    o << "chuted_free_disk_bytes " << number(store.free_disk_bytes) << "\n";
  }

  std::lock_guard lock(mutex_);
  auto histogram = [&](const char* name, const std::string& labels, const Histogram& h) {
    std::uint64_t cumulative = 0;
    const std::string sep = labels.empty() ? "" : ",";
    for (std::size_t k = 0; k < h.counts.size(); ++k) {
      cumulative += h.counts[k];
      const double le = k < h.bounds.size() ? h.bounds[k] : INFINITY;
      o << name << "_bucket{" << labels << sep << "le=\"" << number(le) << "\"} " << cumulative << "\n";
    }
    const std::string braces = labels.empty() ? "" : "{" + labels + "}";
    o << name << "_sum" << braces << " " << number(h.sum) << "\n";
    o << name << "_count" << braces << " " << h.count << "\n";
  };
  header(o, "chuted_job_wait_seconds", "histogram", "Wall time from submit to a job's first start.");
  histogram("chuted_job_wait_seconds", "", wait_);
  header(o, "chuted_job_run_seconds", "histogram",
         "Wall time of a worker's run of a job, by how it ended (QUEUED: stopped by a drain).");
  for (const auto& [state, h] : run_) histogram("chuted_job_run_seconds", "state=\"" + state_name(state) + "\"", h);
  header(o, "chuted_job_steps_per_second", "gauge", "Simulation steps per wall second of each running job.");
  for (const auto& [id, r] : rates_)
    o << "chuted_job_steps_per_second{job=\"" << escape(id) << "\",user=\"" << escape(r.owner) << "\"} "
      << number(r.steps_per_second) << "\n";
  header(o, "chuted_steps_total", "counter", "Simulation steps run by all jobs since the daemon started.");
  o << "chuted_steps_total " << steps_total_ << "\n";
  header(o, "chuted_job_transitions_total", "counter",
         "Job state changes since the daemon started, by state before and after (from NONE: submitted).");
  for (const auto& [key, n] : transitions_)
    o << "chuted_job_transitions_total{from=\"" << (key.first == v1::Job::STATE_UNSPECIFIED ? "NONE" : state_name(key.first))
      << "\",to=\"" << state_name(key.second) << "\"} " << n << "\n";
  header(o, "chuted_rpcs_total", "counter", "RPCs handled, by method and status code.");
  for (const auto& [key, n] : rpcs_) {
    // "/chute.v1.ChuteService/SubmitJob" -> service, method
    std::string full = key.first;
    if (!full.empty() && full[0] == '/') full.erase(0, 1);
    const auto slash = full.rfind('/');
    const std::string service = slash == std::string::npos ? "" : full.substr(0, slash);
    const std::string method = slash == std::string::npos ? full : full.substr(slash + 1);
    o << "chuted_rpcs_total{service=\"" << escape(service) << "\",method=\"" << escape(method) << "\",code=\""
      << key.second << "\"} " << n << "\n";
  }
  return o.str();
}

}  // namespace chute::server
