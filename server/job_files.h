// The files of a job's directory DATA_DIR/jobs/<id>/: their names, and
// which of them FetchResults sends.
#pragma once

#include <array>

namespace chute::server {

inline constexpr const char* kJobSpecFile = "spec.json";          // the filled spec, as it runs
inline constexpr const char* kJobResultsFile = "results.h5";      // once SUCCEEDED
inline constexpr const char* kJobCheckpointFile = "checkpoint.h5";  // while it can resume
inline constexpr const char* kEventsFileName = "events.jsonl";    // EventHub's log
// With output.dump_interval_tau and output.write_final_lammps_data.
inline constexpr const char* kJobTrajectoryFile = "trajectory.lammpstrj";
inline constexpr const char* kJobFinalDataFile = "final.data";
// The LAMMPS data file the job starts from, as the client uploaded it
// (SubmitJobRequest.initial_state). The stored spec's
// geometry.initial_state_lammps_data names it, relative to the job's
// directory.
inline constexpr const char* kJobInitialStateFile = "initial_state.data";

struct FetchableFile {
  const char* name;
  bool required;  // every SUCCEEDED job has it; the others only if the spec asked
};

// What FetchResults sends, in this order: the products of the run, and the
// uploaded initial state, since spec.json names it (a fetched directory is
// then a complete record: `chute run spec.json` there runs the job again).
// Not the checkpoint (gone once a job has SUCCEEDED) nor temporary files
// (*.tmp). A new output of a job is added here.
inline constexpr std::array<FetchableFile, 6> kFetchableFiles{{
    {kJobSpecFile, true},
    {kJobResultsFile, true},
    {kEventsFileName, true},
    {kJobTrajectoryFile, false},
    {kJobFinalDataFile, false},
    {kJobInitialStateFile, false},
}};

}  // namespace chute::server
