// The files of a job's directory, the one place their names are written:
// `chute run --out DIR` and chuted's DATA_DIR/jobs/<id>/ hold the same
// layout, so that a fetched directory is one `chute run --resume` or
// `--extend` understands. Which of them FetchResults sends, and which
// `chute run --force` may replace, are listed here too.
#pragma once

#include <array>

namespace chute::job {

inline constexpr const char* kSpecFile = "spec.json";          // the filled spec, as it runs
inline constexpr const char* kResultsFile = "results.h5";      // once finished
inline constexpr const char* kCheckpointFile = "checkpoint.h5";  // while it can resume
// The finished run's exact final state, next to its results: a checkpoint
// (the particles, the open contacts with their springs and the statistics
// so far) from which extend_chute() goes on. The size of a checkpoint: 136
// bytes per sphere, 56 per open contact, and the lifetime histograms of
// every slab (406 kB for examples/small_chute.json's 1000 spheres).
inline constexpr const char* kFinalStateFile = "final_state.h5";
// With output.dump_interval_tau and output.write_final_lammps_data.
inline constexpr const char* kTrajectoryFile = "trajectory.lammpstrj";
inline constexpr const char* kFinalDataFile = "final.data";

// The daemon's only.
inline constexpr const char* kEventsFile = "events.jsonl";  // EventHub's log
// The LAMMPS data file the job starts from, as the client uploaded it
// (SubmitJobRequest.initial_state). The stored spec's
// geometry.initial_state_lammps_data names it, relative to the job's
// directory.
inline constexpr const char* kInitialStateFile = "initial_state.data";
// Held while a process runs the job (server/job_dir_lock.h).
inline constexpr const char* kRunLockFile = "run.lock";
// A run on another machine (chuted --run-job, server/event_file.h): its
// events, how far the daemon has read them, and how the run ended.
inline constexpr const char* kRunEventsFile = "run-events.jsonl";
inline constexpr const char* kRunEventsCursorFile = "run-events.cursor";
inline constexpr const char* kRunOutcomeFile = "run-outcome.txt";
// A Slurm batch job's id and script (server/slurm_executor.h).
inline constexpr const char* kSlurmJobIdFile = "slurm-job";
inline constexpr const char* kSlurmScriptFile = "slurm-job.sh";

// Which SUCCEEDED jobs have a fetchable file.
enum class Kept {
  kAlways,      // every one: FetchResults fails without it
  kSinceAdded,  // every one that finished since chute began to write it; an
                // older one lacks it and is fetched without it, but a fetch
                // record without it is not complete (chute fetch asks again)
  kIfAsked,     // only where the spec asked for it (or uploaded it)
};

struct FetchableFile {
  const char* name;
  Kept kept;
};

// What FetchResults sends, in this order: the products of the run, its
// final state (so that `chute run --extend` on the fetched directory goes
// on exactly as ExtendJob would), and the uploaded initial state, since
// spec.json names it (a fetched directory is then a complete record: `chute
// run spec.json` there runs the job again). Not the checkpoint (gone once a
// job has SUCCEEDED) nor temporary files (*.tmp). A new output of a job is
// added here.
inline constexpr std::array<FetchableFile, 7> kFetchableFiles{{
    {kSpecFile, Kept::kAlways},
    {kResultsFile, Kept::kAlways},
    {kEventsFile, Kept::kAlways},
    {kFinalStateFile, Kept::kSinceAdded},
    {kTrajectoryFile, Kept::kIfAsked},
    {kFinalDataFile, Kept::kIfAsked},
    {kInitialStateFile, Kept::kIfAsked},
}};

// What `chute run` writes in its directory (and `--force` may remove, with
// their *.tmp), so that a mistyped --out cannot wipe anything else.
inline constexpr std::array<const char*, 6> kRunCommandFiles{
    kSpecFile, kResultsFile, kCheckpointFile, kTrajectoryFile, kFinalDataFile, kFinalStateFile};

}  // namespace chute::job
