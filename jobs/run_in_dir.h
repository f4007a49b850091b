// Running a job in its directory (jobs/job_dir.h): the one lifecycle of a
// run, shared by `chute run` (client/run_command.cc), chuted's local
// workers (server/job_runner.cc) and `chuted --run-job DIR` on a Slurm node
// (server/run_job_dir.cc). What the directory holds decides how the run
// starts; a finished run leaves its results and its final state and no
// checkpoint.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>

#include "core/chute_run.h"
#include "jobs/spec_convert.h"

namespace chute::job {

// How a run in a directory starts.
enum class RunStart {
  kFresh,   // from the spec
  kResume,  // from kCheckpointFile: an unfinished run goes on
  kExtend,  // from kFinalStateFile, no checkpoint: the finished run samples on
};

// What `dir` holds decides: a checkpoint resumes, else a final state
// reached under another spec than `spec_json` (a shorter sampling) extends,
// else the run is fresh. The run's own final state without a checkpoint is
// what a crash after the run finished, before its end was recorded, leaves:
// extending it by nothing cannot be done, so the run starts afresh.
RunStart run_start(const std::filesystem::path& dir, const std::string& spec_json);

// The job `dir` holds, from `spec_json` (its spec.json: a filled spec),
// converted once. An initial state named relative to the directory (an
// upload, kInitialStateFile) is found there. Throws SpecParseError,
// MissingFieldError or ValidationError.
FilledJob stored_job(const std::string& spec_json, const std::filesystem::path& dir);

struct DirRunSettings {
  const std::atomic<bool>* stop = nullptr;  // RunControl::stop
  double progress_interval_seconds = 0.5;
  double checkpoint_wall_seconds = 0.0;     // RunControl::checkpoint_wall_seconds
  ProgressCallback progress;
  // Told just before the core starts, and again when an unusable
  // checkpoint made it start over.
  std::function<void(RunStart)> starting;
  // Set (the daemon): an unusable checkpoint (CheckpointError) costs the
  // time it saved, not the job; it is removed, this is told why, and the
  // run starts as the directory then says. A resumed run that fails for
  // another reason keeps its checkpoint. Unset (`chute run --resume`): the
  // error is thrown.
  std::function<void(const std::string& why)> starting_over;
  // A stopped run's results so far go to kResultsFile (interrupted = 1):
  // `chute run` shows them. The daemon writes none; it resumes the job.
  bool write_interrupted_results = false;
};

// Runs the job in `dir`, creating the directory if missing: writes
// kSpecFile unless it holds `spec_json` already, starts as run_start()
// says, writes kResultsFile (see write_interrupted_results) and, once the
// run has finished, removes kCheckpointFile. `config` is the one spec_json
// converts to (stored_job, fill_job). Throws what the core throws (a run
// that fails, a checkpoint that cannot be resumed, a file that cannot be
// written); the checkpoint then stays.
RunResults run_job_in_dir(const RunConfig& config, const std::string& spec_json,
                          const std::filesystem::path& dir, const DirRunSettings& settings);

}  // namespace chute::job
