// One chute job from start to finish: build the scenario, equilibrate,
// sample, and hand back plain results. `chute run` and the daemon's workers
// go through here; they differ only in what they do with the progress
// snapshots and the results. (The benchmark, bench/chute_bench.cc, steps
// the same Simulation and ChuteObservers in a loop of its own.) What a run
// computes is RunConfig (core/run_config.h); what it hands back is
// core/run_results.h; how it is driven is RunControl, below.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "core/run_config.h"
#include "core/run_results.h"

namespace chute {

using ProgressCallback = std::function<void(const Progress&)>;

// How a run is driven, as opposed to what it computes.
struct RunControl {
  // Polled every step; once set, the run ends after the current step with
  // the results so far (interrupted = true) and, with a checkpoint path,
  // writes a checkpoint first.
  const std::atomic<bool>* stop = nullptr;
  double progress_interval_seconds = 0.5;  // wall time between progress calls
  std::string checkpoint_path;             // empty: no checkpoints
  // With a checkpoint path, also checkpoint once this much wall time has
  // passed since the last checkpoint (or the start), whatever the spec's
  // simulated interval: a crash then loses at most this much work, also in
  // stiff runs whose tau takes hours. 0: no such checkpoints. Where a run
  // checkpoints does not change its results (the checkpoints are exact).
  double checkpoint_wall_seconds = 0.0;
  std::string spec_json;                   // kept in checkpoints; a resume must match it
  std::int64_t stop_after_step = -1;       // for tests: stop as if asked after this step
  // Where the trajectory (config.dump_interval > 0) and the final LAMMPS
  // data file (config.write_final_data) go; empty: not written.
  std::string dump_path;
  std::string final_data_path;
  // Where a run that finishes (not interrupted) keeps its exact final state,
  // a checkpoint that extend_chute() continues from; empty: not kept.
  std::string final_state_path;
};

// Runs the job. `progress` is called about every progress interval and
// once at the end. Throws ValidationError for a bad config and
// std::runtime_error when a checkpoint cannot be written.
RunResults run_chute(const RunConfig& config, const ProgressCallback& progress,
                     const RunControl& control);
// Continues the run saved in control.checkpoint_path. The results equal
// those of an uninterrupted run bit for bit (wall times aside). Throws
// std::runtime_error when the checkpoint is unreadable or belongs to
// another job (its spec_json differs from control.spec_json).
RunResults resume_chute(const RunConfig& config, const ProgressCallback& progress,
                        const RunControl& control);

// Continues the finished run whose final state (RunControl::final_state_path
// of that run) is at `final_state_path`, under `config`, which must be that
// run's with a longer run.sample_tau (the caller checks the rest of the spec:
// the checkpoint's spec_json is that run's). The sampling goes on from the
// exact final state, contact history included, and its statistics are added
// to, so the results equal bit for bit (wall times aside) those of one run
// asked for the longer sampling from the start; only the rheology's
// stretches (omega_mid_blocks) are laid over the extension alone. Throws
// ValidationError (run.sample_tau) when config samples no longer than the
// run did, and std::runtime_error when the state is unreadable or not a
// finished run's.
RunResults extend_chute(const RunConfig& config, const ProgressCallback& progress,
                        const RunControl& control, const std::string& final_state_path);

// The same without checkpoints.
RunResults run_chute(const RunConfig& config, const ProgressCallback& progress,
                     const std::atomic<bool>& stop, double progress_interval_seconds = 0.5);

}  // namespace chute
