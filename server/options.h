// chuted's configuration: what main parses from flags (and from an optional
// flags file) before anything starts.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace chute::server {

struct Options {
  std::string listen = "127.0.0.1:50551";  // host:port; port 0 picks a free one
  std::string data_dir = "chuted-data";    // jobs.db, jobs/<id>/, chuted.addr, chuted.lock
  int workers = 1;             // jobs run at once
  int threads_per_job = 1;     // threads of each job (overrides run.threads)
  int queue_limit = 1000;      // queued jobs; beyond: RESOURCE_EXHAUSTED
  // Per owner (the job's stored owner): queued jobs beyond which a submit
  // is refused, and jobs run at once (the rest wait in the queue); 0: no
  // limit.
  int max_queued_per_user = 500;
  int max_running_per_user = 0;
  // Admin limits on what a job may ask for: the size of its spec (protobuf
  // bytes as submitted) and its cost, flowing spheres x total steps.
  std::int64_t max_spec_bytes = 64 * 1024;
  std::int64_t max_job_particle_steps = 1'000'000'000'000;
  // The largest uploaded file (SubmitJobRequest.initial_state), MiB; gRPC's
  // message limit is raised to match.
  std::int64_t max_upload_mb = 64;
  // A job's estimated peak memory (job_memory.h), MiB; 0: the default,
  // see job_memory_limit_mb().
  std::int64_t max_job_memory_mb = 0;
  // --max-job-memory-mb, or by default kJobMemoryShare of the physical
  // memory over --workers.
  std::int64_t job_memory_limit_mb() const;
  // A finished job's files are removed this long after its results were
  // first fetched, or after it ended when they never are (FAILED and
  // CANCELLED jobs have none to fetch).
  double retention_hours = 7 * 24;
  double unfetched_retention_hours = 30 * 24;
  // Submits are refused while DATA_DIR's file system has less free space.
  std::int64_t min_free_disk_mb = 1024;
  std::string metrics_listen;  // host:port of GET /metrics; empty: none
  // host:port of the read-only web view (server/http/); empty: none.
  std::string http_listen;
  double histogram_interval_seconds = 5.0;  // wall time between histogram and Omega events
  double progress_interval_seconds = 0.5;   // wall time between progress events
  // Simulated time between checkpoints for jobs whose spec asks for none
  // (run.checkpoint_interval_tau = 0), so that a crash loses little.
  double checkpoint_interval_tau = 1.0;
  // Wall time between checkpoints of every running job, whatever its
  // simulated interval (as GROMACS's mdrun -cpt): a crash loses at most this.
  double checkpoint_wall_minutes = 15.0;
  std::string log_level = "info";
  // Identity: the token file (see token_file.h), reread on SIGHUP; or no
  // authentication at all, every caller the one local user.
  std::string token_file;
  bool insecure_no_auth = false;
  // TLS: the server's certificate chain and private key (PEM). Without
  // them the service is plain TCP, allowed with tokens only on loopback.
  std::string tls_cert;
  std::string tls_key;
  // Where jobs run: "local" (the worker threads) or "slurm" (one Slurm batch
  // job each, see slurm_executor.h; --workers is then unused).
  std::string executor = "local";
  std::string slurm_partition, slurm_account, slurm_qos;  // empty: Slurm's default
  std::string slurm_extra;        // more sbatch words, split at spaces
  int slurm_max_jobs = 50;        // chuted's jobs in Slurm at once
  double slurm_poll_seconds = 5;  // between the squeue calls (one for all jobs)
  // Particle-steps per second per thread on the nodes, for --time.
  double slurm_rate = 2e6;
  // Slurm unreachable this long: a job that has not started fails.
  double slurm_unreachable_minutes = 10;
  // --run-job DIR: run the job in DIR in this process and exit (what a
  // Slurm batch job runs on its node, see run_job_dir.h).
  std::string run_job_dir;
  bool hash_token = false;  // --hash-token: print the SHA-256 of the token on stdin and exit
  bool help = false;
  bool version = false;  // --version: print the version and exit
};

class OptionsError : public std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

extern const char* const kChutedUsage;

// --max-job-memory-mb's default: this share of the machine's physical
// memory, divided among the --workers jobs that run at once (so that they
// fit together, with room left for the daemon, the page cache and others).
inline constexpr double kJobMemoryShare = 0.5;
std::int64_t default_max_job_memory_mb(int workers);

// Parses `--name=value` or `--name value` flags; `--config FILE` reads more
// flags from FILE (one per line, `#` comments), later flags winning. Throws
// OptionsError naming the flag.
Options parse_options(const std::vector<std::string>& args);

}  // namespace chute::server
