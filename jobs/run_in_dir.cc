#include "jobs/run_in_dir.h"

#include <fstream>
#include <sstream>
#include <system_error>

#include "core/checkpoint.h"
#include "core/results_file.h"
#include "jobs/atomic_file.h"
#include "jobs/job_dir.h"
#include "jobs/job_spec_json.h"

namespace chute::job {

namespace fs = std::filesystem;

namespace {

bool holds(const fs::path& path, const std::string& text) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return false;
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return in && s.str() == text;
}

}  // namespace

RunStart run_start(const fs::path& dir, const std::string& spec_json) {
  std::error_code ec;
  if (fs::exists(dir / kCheckpointFile, ec)) return RunStart::kResume;
  if (!fs::exists(dir / kFinalStateFile, ec)) return RunStart::kFresh;
  try {
    if (read_checkpoint((dir / kFinalStateFile).string()).spec_json == spec_json) return RunStart::kFresh;
  } catch (const std::exception&) {
    // extend_chute says what is wrong with it.
  }
  return RunStart::kExtend;
}

FilledJob stored_job(const std::string& spec_json, const fs::path& dir) {
  FilledJob job{parse_job_spec_json(spec_json), {}};
  job.config = to_run_config(initial_state_in(job.spec, dir));
  return job;
}

RunResults run_job_in_dir(const RunConfig& config, const std::string& spec_json, const fs::path& dir,
                          const DirRunSettings& settings) {
  fs::create_directories(dir);
  // Written before the run, and again when an extension changed the spec.
  if (!holds(dir / kSpecFile, spec_json)) write_file_atomically(dir / kSpecFile, spec_json);

  RunControl control;
  control.stop = settings.stop;
  control.progress_interval_seconds = settings.progress_interval_seconds;
  control.checkpoint_wall_seconds = settings.checkpoint_wall_seconds;
  control.checkpoint_path = (dir / kCheckpointFile).string();
  control.spec_json = spec_json;
  control.dump_path = (dir / kTrajectoryFile).string();
  control.final_data_path = (dir / kFinalDataFile).string();
  control.final_state_path = (dir / kFinalStateFile).string();
  const auto start = [&](RunStart how) {
    if (settings.starting) settings.starting(how);
    switch (how) {
      case RunStart::kResume: return resume_chute(config, settings.progress, control);
      case RunStart::kExtend: return extend_chute(config, settings.progress, control, control.final_state_path);
      case RunStart::kFresh: break;
    }
    return run_chute(config, settings.progress, control);
  };

  RunResults results;
  const RunStart how = run_start(dir, spec_json);
  if (how == RunStart::kResume && settings.starting_over) {
    try {
      results = start(how);
    } catch (const CheckpointError& e) {
      fs::remove(control.checkpoint_path);
      settings.starting_over(e.what());
      results = start(run_start(dir, spec_json));
    }
  } else {
    results = start(how);
  }
  if (results.interrupted && !settings.write_interrupted_results) return results;
  write_results_file((dir / kResultsFile).string(), results, spec_json);
  // A finished run has nothing left to resume.
  if (!results.interrupted) {
    std::error_code ignored;
    fs::remove(control.checkpoint_path, ignored);
  }
  return results;
}

}  // namespace chute::job
