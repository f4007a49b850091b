#include "server/options.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>

#include <unistd.h>

namespace chute::server {

const char* const kChutedUsage =
    "usage: chuted [--listen HOST:PORT] [--data-dir DIR] [--workers N]\n"
    "              [--threads-per-job N] [--queue-limit N]\n"
    "              [--max-queued-per-user N] [--max-running-per-user N]\n"
    "              [--max-spec-bytes N] [--max-job-particle-steps N]\n"
    "              [--max-upload-mb N] [--max-job-memory-mb N]\n"
    "              [--retention-hours H] [--unfetched-retention-hours H]\n"
    "              [--min-free-disk-mb N] [--metrics-listen HOST:PORT]\n"
    "              [--http-listen HOST:PORT]\n"
    "              [--histogram-interval SECONDS] [--progress-interval SECONDS]\n"
    "              [--checkpoint-interval-tau TAU] [--checkpoint-wall-minutes M]\n"
    "              [--log-level LEVEL]\n"
    "              [--token-file FILE | --insecure-no-auth]\n"
    "              [--tls-cert FILE --tls-key FILE] [--config FILE]\n"
    "              [--executor local|slurm] [--slurm-partition P]\n"
    "              [--slurm-account A] [--slurm-qos Q] [--slurm-max-jobs N]\n"
    "              [--slurm-extra 'SBATCH WORDS'] [--slurm-poll-interval S]\n"
    "              [--slurm-rate PARTICLE_STEPS_PER_S] [--slurm-unreachable-minutes M]\n"
    "       chuted --hash-token < TOKEN\n"
    "       chuted --version\n"
    "       chuted --run-job DIR [--threads-per-job N ...]\n"
    "\n"
    "The chute job daemon: runs submitted jobs one per worker, serves\n"
    "chute.v1.ChuteService, grpc.health.v1 and reflection on --listen.\n"
    "Owners take turns for the workers; within an owner's queue a higher\n"
    "priority runs first.\n"
    "Defaults: --listen 127.0.0.1:50551 --data-dir chuted-data --workers 1\n"
    "--threads-per-job 1 --queue-limit 1000 --max-queued-per-user 500\n"
    "--max-running-per-user 0 (no limit) --max-spec-bytes 65536\n"
    "--max-job-particle-steps 1e12 --max-upload-mb 64 (the LAMMPS data file\n"
    "a job starts from, sent with it) --max-job-memory-mb (a job's estimated\n"
    "peak memory; default half the physical memory over --workers)\n"
    "--retention-hours 168 (after the first fetch)\n"
    "--unfetched-retention-hours 720 (after the end, never fetched)\n"
    "--min-free-disk-mb 1024 --metrics-listen '' (off) --histogram-interval 5\n"
    "--progress-interval 0.5 --checkpoint-interval-tau 1 (for specs that set\n"
    "none) --checkpoint-wall-minutes 15 (every job, whatever its spec)\n"
    "--log-level info.\n"
    "--metrics-listen serves Prometheus text on GET /metrics (port 0 picks a\n"
    "free one, written to DATA_DIR/metrics.addr).\n"
    "--http-listen serves the read-only web view and its JSON endpoints\n"
    "(README \"Watching in the browser\"; port 0 picks a free one, written to\n"
    "DATA_DIR/http.addr), with the same tokens, TLS files and loopback rule.\n"
    "--config FILE reads flags from FILE, one per line (# comments).\n"
    "SIGTERM or SIGINT: stop taking jobs, checkpoint running ones, exit; they\n"
    "continue at the next start.\n"
    "\n"
    "Identity: --token-file FILE lists who may call, one token a line,\n"
    "  USER ROLE SHA256HEX    (# comments; ROLE is user or admin)\n"
    "where SHA256HEX is the SHA-256 of the token, printed by\n"
    "  printf %s \"$TOKEN\" | chuted --hash-token\n"
    "(a trailing newline on stdin is not part of the token). Clients send\n"
    "'authorization: Bearer TOKEN'; none or an unknown one: UNAUTHENTICATED.\n"
    "A user sees and acts on their own jobs, an admin on all; another's job\n"
    "is NOT_FOUND, as a missing one. SIGHUP rereads the file (a malformed\n"
    "file keeps the old tokens and logs an error); remove a line and SIGHUP\n"
    "to revoke a token.\n"
    "A malformed file at startup is refused, naming the line. grpc.health.v1\n"
    "and reflection need no token. --insecure-no-auth: no tokens, every caller\n"
    "is the local user with the admin role (single-user machines only).\n"
    "\n"
    "TLS: --tls-cert FILE --tls-key FILE (PEM) serve TLS; clients pass the CA\n"
    "with chute --tls-ca. Without TLS, chuted refuses to start with tokens\n"
    "on an address other than loopback (127.0.0.0/8, ::1, localhost);\n"
    "--http-listen likewise.\n"
    "\n"
    "Slurm: --executor slurm runs each job as one Slurm batch job (sbatch;\n"
    "SLURM_CONF is honoured) instead of on --workers threads, at most\n"
    "--slurm-max-jobs (default 50) at once; DATA_DIR must be on a file system\n"
    "the nodes share, at the same path, and chuted at the same path on them.\n"
    "Defaults: --slurm-poll-interval 5 --slurm-rate 2e6 (per thread, for\n"
    "--time) --slurm-unreachable-minutes 10. --run-job DIR runs one job\n"
    "directory in this process (what the batch job runs on its node).\n";

std::int64_t default_max_job_memory_mb(int workers) {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  // Unknown (never on Linux): no default limit beyond what allocation allows.
  if (pages <= 0 || page <= 0) return std::int64_t{1} << 40;
  const double mb = static_cast<double>(pages) * static_cast<double>(page) / (1024.0 * 1024.0);
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(kJobMemoryShare * mb / std::max(workers, 1)));
}

std::int64_t Options::job_memory_limit_mb() const {
  return max_job_memory_mb > 0 ? max_job_memory_mb : default_max_job_memory_mb(workers);
}

namespace {

// An uploaded file and its request within one gRPC message (an int).
constexpr std::int64_t kMaxUploadMb = 1024;

int to_int(const std::string& flag, const std::string& v, int lo) {
  std::size_t used = 0;
  int x = 0;
  try {
    x = std::stoi(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || v.empty() || x < lo)
    throw OptionsError(flag + " " + v + ": expected an integer >= " + std::to_string(lo));
  return x;
}

// The whole of `v` as a number, or NaN (which fails every range check).
double parse_number(const std::string& v) {
  std::size_t used = 0;
  double x = std::nan("");
  try {
    x = std::stod(v, &used);
  } catch (const std::exception&) {
    return std::nan("");
  }
  return used == v.size() ? x : std::nan("");
}

double to_positive(const std::string& flag, const std::string& v) {
  const double x = parse_number(v);
  if (!(x > 0.0) || x > 1e12) throw OptionsError(flag + " " + v + ": expected a positive number");
  return x;
}

double to_nonnegative(const std::string& flag, const std::string& v) {
  const double x = parse_number(v);
  if (!(x >= 0.0) || x > 1e12) throw OptionsError(flag + " " + v + ": expected a number >= 0");
  return x;
}

// A count that may be written 1e12.
std::int64_t to_count(const std::string& flag, const std::string& v, std::int64_t lo) {
  const double x = parse_number(v);
  if (!(x == std::floor(x)) || x < static_cast<double>(lo) || x > 9e18)
    throw OptionsError(flag + " " + v + ": expected an integer >= " + std::to_string(lo));
  return static_cast<std::int64_t>(x);
}

std::vector<std::string> read_flags_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw OptionsError("--config " + path + ": cannot read");
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line)) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    // sbatch's words stay one value: the rest of the line.
    if (line.rfind("--slurm-extra ", 0) == 0) {
      out.push_back("--slurm-extra");
      out.push_back(line.substr(14));
      continue;
    }
    std::istringstream words(line);
    std::string word;
    while (words >> word) out.push_back(word);
  }
  return out;
}

void apply(Options& o, const std::vector<std::string>& args, int depth) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string flag = args[i], value;
    if (flag == "-h" || flag == "--help") {
      o.help = true;
      continue;
    }
    if (flag == "--insecure-no-auth") {
      o.insecure_no_auth = true;
      continue;
    }
    if (flag == "--hash-token") {
      o.hash_token = true;
      continue;
    }
    if (flag == "--version") {
      o.version = true;
      continue;
    }
    if (flag.rfind("--", 0) != 0) throw OptionsError("unexpected argument '" + flag + "'");
    const auto eq = flag.find('=');
    if (eq != std::string::npos) {
      value = flag.substr(eq + 1);
      flag.erase(eq);
    }
    static const char* const kKnown[] = {"--listen", "--data-dir", "--workers", "--threads-per-job",
                                         "--queue-limit", "--histogram-interval", "--progress-interval",
                                         "--checkpoint-interval-tau", "--checkpoint-wall-minutes", "--log-level", "--config",
                                         "--token-file", "--tls-cert", "--tls-key",
                                         "--max-queued-per-user", "--max-running-per-user",
                                         "--max-spec-bytes", "--max-job-particle-steps", "--retention-hours",
                                         "--unfetched-retention-hours", "--min-free-disk-mb",
                                         "--metrics-listen", "--http-listen", "--max-upload-mb", "--max-job-memory-mb",
                                         "--executor", "--slurm-partition",
                                         "--slurm-account", "--slurm-qos", "--slurm-extra", "--slurm-max-jobs",
                                         "--slurm-poll-interval", "--slurm-rate", "--slurm-unreachable-minutes",
                                         "--run-job"};
    if (std::find(std::begin(kKnown), std::end(kKnown), flag) == std::end(kKnown))
      throw OptionsError("unknown flag " + flag + " (see chuted --help)");
    if (eq == std::string::npos) {
      if (i + 1 >= args.size()) throw OptionsError(flag + " needs a value");
      value = args[++i];
    }
    if (flag == "--listen") o.listen = value;
    else if (flag == "--data-dir") o.data_dir = value;
    else if (flag == "--workers") o.workers = to_int(flag, value, 1);
    else if (flag == "--threads-per-job") o.threads_per_job = to_int(flag, value, 1);
    else if (flag == "--queue-limit") o.queue_limit = to_int(flag, value, 1);
    else if (flag == "--max-queued-per-user") o.max_queued_per_user = to_int(flag, value, 0);
    else if (flag == "--max-running-per-user") o.max_running_per_user = to_int(flag, value, 0);
    else if (flag == "--max-spec-bytes") o.max_spec_bytes = to_count(flag, value, 1);
    else if (flag == "--max-job-particle-steps") o.max_job_particle_steps = to_count(flag, value, 1);
    else if (flag == "--max-upload-mb") {
      // gRPC's message size is an int: 2 GiB less the rest of the request.
      o.max_upload_mb = to_count(flag, value, 1);
      if (o.max_upload_mb > kMaxUploadMb)
        throw OptionsError(flag + " " + value + ": allowed at most " + std::to_string(kMaxUploadMb));
    } else if (flag == "--max-job-memory-mb") o.max_job_memory_mb = to_count(flag, value, 1);
    else if (flag == "--retention-hours") o.retention_hours = to_nonnegative(flag, value);
    else if (flag == "--unfetched-retention-hours") o.unfetched_retention_hours = to_nonnegative(flag, value);
    else if (flag == "--min-free-disk-mb") o.min_free_disk_mb = to_count(flag, value, 0);
    else if (flag == "--metrics-listen") o.metrics_listen = value;
    else if (flag == "--http-listen") o.http_listen = value;
    else if (flag == "--histogram-interval") o.histogram_interval_seconds = to_positive(flag, value);
    else if (flag == "--progress-interval") o.progress_interval_seconds = to_positive(flag, value);
    else if (flag == "--checkpoint-interval-tau") o.checkpoint_interval_tau = to_positive(flag, value);
    else if (flag == "--checkpoint-wall-minutes") o.checkpoint_wall_minutes = to_positive(flag, value);
    else if (flag == "--log-level") o.log_level = value;
    else if (flag == "--token-file") o.token_file = value;
    else if (flag == "--tls-cert") o.tls_cert = value;
    else if (flag == "--tls-key") o.tls_key = value;
    else if (flag == "--executor") {
      if (value != "local" && value != "slurm")
        throw OptionsError("--executor " + value + ": expected local or slurm");
      o.executor = value;
    } else if (flag == "--slurm-partition") o.slurm_partition = value;
    else if (flag == "--slurm-account") o.slurm_account = value;
    else if (flag == "--slurm-qos") o.slurm_qos = value;
    else if (flag == "--slurm-extra") o.slurm_extra = value;
    else if (flag == "--slurm-max-jobs") o.slurm_max_jobs = to_int(flag, value, 1);
    else if (flag == "--slurm-poll-interval") o.slurm_poll_seconds = to_positive(flag, value);
    else if (flag == "--slurm-rate") o.slurm_rate = to_positive(flag, value);
    else if (flag == "--slurm-unreachable-minutes") o.slurm_unreachable_minutes = to_positive(flag, value);
    else if (flag == "--run-job") o.run_job_dir = value;
    else if (flag == "--config") {
      if (depth > 0) throw OptionsError("--config inside a --config file");
      apply(o, read_flags_file(value), depth + 1);
    } else throw OptionsError("unknown flag " + flag);
  }
  if (o.listen.empty()) throw OptionsError("--listen is empty");
  if (o.data_dir.empty()) throw OptionsError("--data-dir is empty");
  if (depth == 0) {
    if (o.tls_cert.empty() != o.tls_key.empty())
      throw OptionsError("--tls-cert and --tls-key go together: give both or neither");
    if (o.insecure_no_auth && !o.token_file.empty())
      throw OptionsError("--insecure-no-auth and --token-file exclude each other: give one");
  }
}

}  // namespace

Options parse_options(const std::vector<std::string>& args) {
  Options o;
  apply(o, args, 0);
  return o;
}

}  // namespace chute::server
