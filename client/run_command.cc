#include "client/run_command.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/progress_bar.h"
#include "client/results_dir.h"
#include "client/spec_file.h"
#include "client/run_options.h"
#include "client/stop_signal.h"
#include "core/checkpoint.h"
#include "core/chute_run.h"
#include "jobs/atomic_file.h"
#include "jobs/extend_spec.h"
#include "jobs/job_dir.h"
#include "jobs/job_spec_json.h"
#include "jobs/run_in_dir.h"
#include "jobs/spec_convert.h"
#include "jobs/sweep_grid.h"

namespace chute::cli {

namespace {

namespace fs = std::filesystem;

// "-" reads the spec from standard input; bounded, as every spec read.
std::string read_spec_text(const std::string& path) { return read_bounded(path, kMaxSpecFileBytes); }

struct ValidJob {
  RunConfig config;
  std::string spec_json;  // the filled spec, stored as spec.json and in results.h5
};

// The spec as written, with --threads applied and a relative initial
// state made relative to the spec file, stored absolute so that spec.json
// means the same from any directory.
v1::JobSpec read_base_spec(const RunOptions& opt) {
  v1::JobSpec spec = job::parse_job_spec_json(read_spec_text(opt.spec_path));
  if (opt.threads) spec.mutable_run()->set_threads(*opt.threads);
  auto& geometry = *spec.mutable_geometry();
  if (geometry.has_initial_state_lammps_data()) {
    fs::path data = geometry.initial_state_lammps_data();
    if (data.is_relative() && opt.spec_path != "-") data = fs::path(opt.spec_path).parent_path() / data;
    geometry.set_initial_state_lammps_data(fs::absolute(data).lexically_normal().string());
  }
  return spec;
}

// Everything that can be wrong with the spec is found here, before the
// results directory exists.
ValidJob load_job(const RunOptions& opt) {
  job::FilledJob filled = job::fill_job(read_base_spec(opt));
  return ValidJob{std::move(filled.config), job::job_spec_to_json(filled.spec)};
}

// The spread of Omega(h/2) between stretches of the sampling, when known.
std::string block_note(const RheologyResults& rh) {
  if (!std::isfinite(rh.omega_mid_block_err)) return "";
  int fitted = 0;
  for (double o : rh.omega_mid_blocks) fitted += std::isfinite(o) ? 1 : 0;
  char buf[96];
  std::snprintf(buf, sizeof buf, " +- %.2g (from %d fits of consecutive stretches of the sampling)",
                rh.omega_mid_block_err, fitted);
  return buf;
}

// When the flow became steady, against when sampling began: a run whose
// equilibration was capped may turn steady only during its sample.
std::string steady_note(const RunResults& r) {
  const double sample_start = static_cast<double>(r.steps_equilibrate) * r.dt;
  char buf[200];
  if (!r.steady_reached)
    std::snprintf(buf, sizeof buf, "steady state not detected (sampling began at %.4g tau)", sample_start);
  else if (r.steady_time <= sample_start + 0.5 * r.dt)
    std::snprintf(buf, sizeof buf, "steady from %.4g tau", r.steady_time);
  else
    std::snprintf(buf, sizeof buf,
                  "steady only from %.4g tau, after sampling began at %.4g tau: the sample opens on a flow "
                  "still settling", r.steady_time, sample_start);
  return buf;
}

// How far the flow crept while it was sampled; flagged when its kinetic
// energy moved by more than the tolerance the steady test allows over its
// span of windows.
std::string drift_note(const RunResults& r, double steady_tolerance) {
  const SamplingDrift& d = r.drift;
  if (!std::isfinite(d.ke_change)) return "";
  char line[200], flag[120] = "";
  std::snprintf(line, sizeof line,
                "chute: over the sampling the kinetic energy changed %+.2g%% and mean vx %+.2g%% "
                "(least-squares lines through %lld time-series samples)",
                100.0 * d.ke_change, 100.0 * d.vx_mean_change, static_cast<long long>(d.samples));
  if (std::fabs(d.ke_change) > steady_tolerance)
    std::snprintf(flag, sizeof flag, ": more than the steady tolerance of %.2g%%, the averages mix a drifting flow",
                  100.0 * steady_tolerance);
  return std::string(line) + flag + "\n";
}

void print_summary(const RunResults& r, const RunConfig& config, const fs::path& dir) {
  const long long steps = r.steps_equilibrate + r.steps_sample;
  std::fprintf(stderr, "chute: %s %lld steps (%lld equilibrate + %lld sample) in %.1f s wall, %.3g particle-steps/s; results in %s\n",
               r.interrupted ? "interrupted after" : "done:", steps,
               static_cast<long long>(r.steps_equilibrate), static_cast<long long>(r.steps_sample),
               r.wall_seconds, r.particle_steps_per_second, dir.c_str());
  if (r.steps_sample == 0) return;
  const LifetimeResults& lt = r.contacts;
  const RheologyResults& rh = r.rheology;
  std::fprintf(stderr,
               "chute: h = %.1f d, n_c = %.2f, <tau_c*> = %.2f, tau_l* = %.3g, tau*_max = %.3g "
               "(%lld bulk contacts, %lld censored); %s\n",
               rh.h, lt.n_c, lt.bulk.mean_tau_star, lt.bulk.tau_l_star, lt.bulk.max_tau_star,
               static_cast<long long>(lt.bulk.count), static_cast<long long>(lt.censored),
               steady_note(r).c_str());
  std::fputs(drift_note(r, config.steady_tolerance).c_str(), stderr);
  if (rh.fit.ok)
    std::fprintf(stderr,
                 "chute: fit sigma = kappa gdot^2 + beta gdot over z in [%.1f, %.1f]: kappa = %.4g +- %.2g, "
                 "beta = %.4g +- %.2g, Omega(h/2) = %.3g%s, gdot(h/2) tau_l = %.3g\n",
                 rh.fit.z_lo, rh.fit.z_hi, rh.fit.kappa, rh.fit.kappa_err, rh.fit.beta,
                 rh.fit.beta_err, rh.omega_mid, block_note(rh).c_str(), rh.gdot_tau_l_mid);
  else if (rh.fit.points < 4)
    std::fprintf(stderr, "chute: no fit of sigma = kappa gdot^2 + beta gdot: the bulk holds %d slabs, at least 4 "
                 "are needed; no Omega\n", rh.fit.points);
  else if (rh.fit.kappa == 0.0)
    std::fprintf(stderr, "chute: no fit of sigma = kappa gdot^2 + beta gdot: vx does not grow with height over "
                 "z in [%.1f, %.1f]; no Omega\n", rh.fit.z_lo, rh.fit.z_hi);
  else if (!(rh.fit.kappa > 1e-12) || !std::isfinite(rh.fit.kappa_err))
    // kappa ran off to zero: the error is 0 * (a singular covariance).
    std::fprintf(stderr,
                 "chute: fit sigma = kappa gdot^2 + beta gdot over z in [%.1f, %.1f]: kappa runs to 0 "
                 "(beta = %.4g: the profile is fitted by the linear law alone); no Omega\n",
                 rh.fit.z_lo, rh.fit.z_hi, rh.fit.beta);
  else
    std::fprintf(stderr,
                 "chute: fit sigma = kappa gdot^2 + beta gdot over z in [%.1f, %.1f]: the profile does not "
                 "separate kappa from beta (kappa = %.3g +- %.2g); no Omega\n",
                 rh.fit.z_lo, rh.fit.z_hi, rh.fit.kappa, rh.fit.kappa_err);
  std::fprintf(stderr, "chute: observables took %.1f%% of the stepping time\n",
               r.stepping_seconds > 0.0 ? 100.0 * r.observer_seconds / r.stepping_seconds : 0.0);
}

// Runs (or resumes) one job in `dir`, whose spec.json is written already.
// Makes DIR ready for a fresh run (prepare_results_dir) and writes its
// spec.json; reports a failure as one error line and returns the exit
// status (kExitUsage for an unusable DIR), kExitOk otherwise.
int start_results_dir(const fs::path& dir, bool force, const std::string& spec_json) {
  try {
    prepare_results_dir(dir, force);
    job::write_file_atomically(dir / job::kSpecFile, spec_json);
  } catch (const ResultsDirError& e) {
    print_error(e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  return kExitOk;
}

// Runs the job in `dir` (jobs/run_in_dir.h): afresh, from its checkpoint
// (--resume, a sweep's stopped point) or on from its final state
// (--extend), as the directory says; what was asked was checked before.
int run_job(const ValidJob& job, const fs::path& dir, const RunOptions& opt) {
  ProgressBar bar(stderr);
  job::DirRunSettings settings;
  settings.stop = &install_stop_handlers();
  settings.checkpoint_wall_seconds = 60.0 * opt.checkpoint_wall_minutes;
  settings.progress = [&bar](const Progress& p) { bar.update(p); };
  settings.write_interrupted_results = true;
  RunResults results;
  try {
    results = job::run_job_in_dir(job.config, job.spec_json, dir, settings);
  } catch (const std::exception& e) {
    bar.finish();
    print_error(std::string("run failed: ") + e.what());
    return kExitFailure;
  }
  bar.finish();
  print_summary(results, job.config, dir);
  return results.interrupted ? kExitInterrupted : kExitOk;
}

// chute run SPEC --set ... / --points FILE --out DIR: the sweep's points one
// after another, each in DIR/<job-name>/ as `chute fetch SWEEP --into DIR`
// lays them out. Every point is checked before the first runs. A point
// whose directory holds its finished results (same spec, no checkpoint) is
// skipped, one with a checkpoint resumed, so that the same command after an
// interruption carries on where it stopped.
int run_sweep(const RunOptions& opt) {
  std::vector<std::pair<std::string, ValidJob>> jobs;  // directory name, job
  const std::string& where = opt.points_path.empty() ? opt.spec_path : opt.points_path;
  try {
    job::SweepGrid grid;
    grid.base = read_base_spec(opt);
    for (const auto& s : opt.sets) grid.axes.push_back(job::parse_axis(s));
    if (!opt.points_path.empty()) {
      try {
        job::parse_points_csv(read_bounded(opt.points_path, kMaxSpecFileBytes), grid.point_fields, grid.points);
      } catch (const job::SweepGridError&) {
        throw;
      } catch (const std::exception& e) {
        throw job::SweepGridError(e.what());
      }
    }
    const auto points = job::expand_sweep(grid);
    const auto filled = job::filled_points(points);
    for (std::size_t i = 0; i < points.size(); ++i)
      jobs.emplace_back(results_dir_name(points[i].name),
                        ValidJob{filled[i].config, job::job_spec_to_json(filled[i].spec)});
  } catch (const job::SweepGridError& e) {
    print_error(where + ": " + e.what());
    return kExitUsage;
  } catch (const job::SweepPointError& e) {
    print_error(where + ": " + e.what() + "; nothing was run");
    return kExitUsage;
  } catch (const std::exception& e) {
    print_error(opt.spec_path + ": " + e.what());
    return kExitUsage;
  }
  const fs::path root = opt.out_dir;
  // What is in the way is found before anything runs.
  std::vector<char> state(jobs.size(), 'n');  // n: new, d: done, r: resume
  // Its own spec.json and nothing else of use (killed before a checkpoint):
  // started afresh in place.
  std::vector<char> own(jobs.size(), 0);
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const fs::path dir = root / jobs[i].first;
    std::error_code ec;
    if (!fs::exists(dir / job::kSpecFile, ec)) continue;
    std::string stored;
    try {
      stored = read_spec_text((dir / job::kSpecFile).string());
    } catch (const std::exception&) {
    }
    if (stored != jobs[i].second.spec_json) {
      if (opt.force) continue;
      print_error(dir.string() + " holds the results of another spec (--force replaces them)");
      return kExitUsage;
    }
    own[i] = 1;
    if (fs::exists(dir / job::kCheckpointFile, ec)) state[i] = 'r';
    else if (fs::exists(dir / job::kResultsFile, ec)) state[i] = 'd';
  }
  int failed = 0;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const fs::path dir = root / jobs[i].first;
    std::fprintf(stderr, "chute: point %zu of %zu: %s\n", i + 1, jobs.size(), dir.c_str());
    if (state[i] == 'd') {
      std::fprintf(stderr, "chute: %s: done already, skipped\n", dir.c_str());
      continue;
    }
    if (state[i] == 'n')
      if (const int rc = start_results_dir(dir, opt.force || own[i], jobs[i].second.spec_json); rc != kExitOk)
        return rc;
    const int rc = run_job(jobs[i].second, dir, opt);
    if (rc == kExitInterrupted) {
      std::fprintf(stderr, "chute: sweep stopped at point %zu of %zu; the same command carries on from there\n",
                   i + 1, jobs.size());
      return rc;
    }
    if (rc != kExitOk) ++failed;
  }
  std::fprintf(stderr, "chute: sweep of %zu points in %s: %zu succeeded, %d failed\n", jobs.size(), root.c_str(),
               jobs.size() - static_cast<std::size_t>(failed), failed);
  return failed ? kExitFailure : kExitOk;
}

}  // namespace

int run_command(const std::vector<std::string>& args) {
  RunOptions opt;
  try {
    opt = parse_run_options(args);
  } catch (const UsageError& e) {
    print_error(e.what());
    return kExitUsage;
  }
  if (opt.help) {
    std::fputs(kRunUsage, stdout);
    return kExitOk;
  }

  if (!opt.sets.empty() || !opt.points_path.empty()) return run_sweep(opt);
  const bool resume = !opt.resume_dir.empty();
  const bool extend = !opt.extend_dir.empty();
  const fs::path dir = resume ? opt.resume_dir : extend ? opt.extend_dir : opt.out_dir;
  const fs::path final_state = dir / job::kFinalStateFile;
  ValidJob job;
  if (extend) {
    if (fs::exists(dir / job::kCheckpointFile)) {
      print_error("--extend " + dir.string() + ": " + job::kCheckpointFile +
                  " holds an unfinished run; finish it first with chute run --resume " + dir.string());
      return kExitUsage;
    }
    if (!fs::exists(final_state)) {
      print_error("--extend " + dir.string() + ": no " + job::kFinalStateFile +
                  " (the run did not finish, or was run or fetched by a chute that kept no final state)");
      return kExitUsage;
    }
    // The spec the final state was reached under, not spec.json: an
    // extension that died before its first checkpoint left spec.json ahead.
    try {
      job::FilledJob extended = job::extended_job(read_checkpoint(final_state.string()).spec_json,
                                                  *opt.extend_sample_tau, "--sample-tau", dir);
      job.spec_json = job::job_spec_to_json(extended.spec);
      job.config = std::move(extended.config);
    } catch (const std::exception& e) {
      print_error("--extend " + dir.string() + ": " + e.what());
      return kExitUsage;
    }
    try {
      job::write_file_atomically(dir / job::kSpecFile, job.spec_json);
    } catch (const std::exception& e) {
      print_error(e.what());
      return kExitFailure;
    }
  } else if (resume) {
    // Resume what was stored, byte for byte: the checkpoint checks it.
    const fs::path spec_path = dir / job::kSpecFile;
    try {
      job.spec_json = read_spec_text(spec_path.string());
      job.config = job::stored_job(job.spec_json, dir).config;
    } catch (const std::exception& e) {
      print_error(spec_path.string() + ": " + e.what());
      return kExitUsage;
    }
    if (!fs::exists(dir / job::kCheckpointFile)) {
      print_error("--resume " + dir.string() + ": no " + job::kCheckpointFile +
                  " (the run finished, or never wrote one)");
      return kExitUsage;
    }
  } else {
    try {
      job = load_job(opt);
    } catch (const std::exception& e) {
      print_error(opt.spec_path + ": " + e.what());
      return kExitUsage;
    }
    if (const int rc = start_results_dir(dir, opt.force, job.spec_json); rc != kExitOk) return rc;
  }

  const int rc = run_job(job, dir, opt);
  if (rc == kExitInterrupted) std::fprintf(stderr, "chute: continue with: chute run --resume %s\n", dir.c_str());
  return rc;
}

}  // namespace chute::cli
