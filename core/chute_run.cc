#include "core/chute_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "core/checkpoint.h"
#include "core/lammps_data.h"
#include "core/lammps_dump.h"
#include "core/chute_observers.h"
#include "core/steady_state.h"
#include "core/simulation.h"
#include "core/validation_error.h"

namespace chute {

namespace {

using Clock = std::chrono::steady_clock;

std::int64_t steps_for(double duration, double dt) {
  return static_cast<std::int64_t>(std::llround(duration / dt));
}
std::int64_t interval_steps(double interval, double dt) {
  return std::max<std::int64_t>(1, steps_for(interval, dt));
}

double mean_vx(const Particles& p) {
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.frozen[i]) continue;
    sum += p.v[i].x;
    ++n;
  }
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Goes off `seconds` of wall time after each restart (never when off).
class WallAlarm {
 public:
  WallAlarm(bool on, double seconds)
      : on_(on),
        every_(std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(on ? seconds : 0.0))) {
    restart();
  }
  bool due(Clock::time_point now) const { return on_ && now >= next_; }
  void restart() { next_ = Clock::now() + every_; }

 private:
  bool on_;
  Clock::duration every_;
  Clock::time_point next_;
};

// One run, fresh or resumed: the simulation, its observers and the run
// loop's own state, which together are exactly what a checkpoint holds.
class Runner {
 public:
  Runner(const RunConfig& config, const RunControl& control, ChuteState scenario)
      : Runner(config, control, scenario.box, std::move(scenario.particles)) {
    base_particles_ =
        static_cast<std::int64_t>(sim_.particles().size()) - config.geometry.flowing_particles;
    record();
  }

  Runner(const RunConfig& config, const RunControl& control, RunCheckpoint cp)
      : Runner(config, control, cp.box, std::move(cp.sim)) {
    base_particles_ = cp.base_particles;
    sample_begin_ = cp.sample_begin;
    timeseries_ = std::move(cp.timeseries);
    steady_.restore(cp.steady);
    if (sampling()) observers_.restore(cp.observers, sim_);
  }

  // Steps to the end of the sampling (or a stop) and hands back the results.
  RunResults run(const ProgressCallback& progress, bool resumed);

  // An extension of a finished run: checks that config samples longer and
  // lays the stretches over the steps still to come.
  void extend() {
    if (!sampling())
      throw std::runtime_error("the state is not a finished run's (it never began sampling)");
    const std::int64_t done = sim_.step_count() - sample_begin_;
    if (n_sample_ <= done)
      throw ValidationError("run.sample_tau", format_number(config_.sample_time),
                            "more than the " + format_number(static_cast<double>(done) * dt_) +
                                " tau already sampled");
    observers_.restart_stretches(sim_.step_count(), n_sample_ - done);
  }

 private:
  // `start`: the particles of a fresh run or the state of a checkpoint.
  template <class Start>
  Runner(const RunConfig& config, const RunControl& control, const Box& box, Start&& start)
      : config_(config),
        control_(control),
        dt_(config.effective_dt()),
        n_flowing_(static_cast<double>(config.geometry.flowing_particles)),
        every_ts_(interval_steps(config.timeseries_interval, dt_)),
        n_eq_(steps_for(config.equilibrate_time, dt_)),
        n_sample_(std::max<std::int64_t>(1, steps_for(config.sample_time, dt_))),
        sim_(std::forward<Start>(start), box, config.contact, options()),
        steady_(window_samples(), config.steady_tolerance, config.steady_windows),
        observers_(config, box, config.contact.collision_time(), dt_) {}

  SimulationOptions options() const {
    SimulationOptions opt;
    opt.dt = dt_;
    opt.skin = config_.skin;
    opt.threads = config_.threads;
    opt.gravity = chute_gravity(config_.angle_deg);
    return opt;
  }
  std::int64_t window_samples() const {
    return std::max<std::int64_t>(
        1, std::llround(config_.steady_window / (static_cast<double>(every_ts_) * dt_)));
  }
  bool sampling() const { return sample_begin_ >= 0; }
  bool sampling_done() const { return sampling() && sim_.step_count() >= sample_begin_ + n_sample_; }
  // Both phases; the equilibration's length is known once sampling began.
  std::int64_t total_steps() const { return (sampling() ? sample_begin_ : n_eq_) + n_sample_; }

  void open_dump(bool resumed);
  bool step_until_done(const ProgressCallback& progress);
  bool stop_requested() const;
  void start_sampling_when_due();
  void advance();
  void record();
  void checkpoint() const { checkpoint_to(control_.checkpoint_path); }
  void checkpoint_to(const std::string& path) const;
  void report(const ProgressCallback& progress, Phase phase);
  void write_final_files(bool interrupted) const;
  RunResults results(bool interrupted) const;

  RunConfig config_;
  RunControl control_;
  double dt_, n_flowing_;
  std::int64_t every_ts_;           // steps between time-series samples
  std::int64_t n_eq_, n_sample_;    // steps of each phase (equilibration: at most)
  Simulation sim_;
  SteadyStateDetector steady_;
  ChuteObservers observers_;
  std::int64_t base_particles_ = 0;
  std::int64_t sample_begin_ = -1;  // step at which sampling began
  TimeSeries timeseries_;
  std::optional<LammpsDumpWriter> dump_;
  Clock::time_point stepping_start_ = Clock::now();
  std::int64_t first_step_ = 0;  // of this process, for the rate
  double observer_seconds_ = 0.0;
};

RunResults Runner::run(const ProgressCallback& progress, bool resumed) {
  stepping_start_ = Clock::now();
  first_step_ = sim_.step_count();
  open_dump(resumed);
  const bool interrupted = step_until_done(progress);
  write_final_files(interrupted);
  RunResults res = results(interrupted);
  report(progress, Phase::kDone);
  return res;
}

// A resumed run appends to the trajectory it had written.
void Runner::open_dump(bool resumed) {
  if (config_.dump_interval <= 0.0 || control_.dump_path.empty()) return;
  dump_.emplace(control_.dump_path, resumed);
  if (!resumed) dump_->write(sim_.step_count(), sim_.box(), sim_.particles());
}

// The step loop, with the checkpoints, trajectory snapshots and progress
// reports that fall due between steps. True when stopped early (after a
// checkpoint).
bool Runner::step_until_done(const ProgressCallback& progress) {
  const std::int64_t every_cp =
      config_.checkpoint_interval > 0.0 ? interval_steps(config_.checkpoint_interval, dt_) : 0;
  const std::int64_t every_dump = dump_ ? interval_steps(config_.dump_interval, dt_) : 0;
  // The first report waits one interval, when the rate means something.
  WallAlarm report_due(true, control_.progress_interval_seconds);
  WallAlarm wall_checkpoint_due(
      control_.checkpoint_wall_seconds > 0.0 && !control_.checkpoint_path.empty(),
      control_.checkpoint_wall_seconds);
  while (!sampling_done()) {
    if (stop_requested()) {
      checkpoint();
      return true;
    }
    start_sampling_when_due();
    advance();
    const std::int64_t s = sim_.step_count();
    // One clock read a step serves both wall-time tests.
    const auto now = Clock::now();
    if ((every_cp > 0 && s % every_cp == 0) || wall_checkpoint_due.due(now)) {
      checkpoint();
      wall_checkpoint_due.restart();
    }
    if (every_dump > 0 && s % every_dump == 0) dump_->write(s, sim_.box(), sim_.particles());
    if (report_due.due(now)) {
      report(progress, sampling() ? Phase::kSample : Phase::kEquilibrate);
      report_due.restart();
    }
  }
  return false;
}

bool Runner::stop_requested() const {
  const bool asked = control_.stop && control_.stop->load(std::memory_order_relaxed);
  return asked || (control_.stop_after_step >= 0 && sim_.step_count() >= control_.stop_after_step);
}

void Runner::start_sampling_when_due() {
  if (sampling()) return;
  if (sim_.step_count() >= n_eq_ || (config_.equilibrate_until_steady && steady_.steady())) {
    sample_begin_ = sim_.step_count();
    observers_.start(sim_);
  }
}

// One step, then the time series and (while sampling) the observers.
void Runner::advance() {
  sim_.step();
  if (sim_.step_count() % every_ts_ == 0) record();
  if (!sampling()) return;
  const auto t0 = Clock::now();
  observers_.after_step(sim_);
  observer_seconds_ += seconds_since(t0);
}

void Runner::record() {
  const double ke = sim_.kinetic_energy() / n_flowing_;
  // The cheapest sign that the simulation blew up; nothing after it would
  // mean anything.
  if (!std::isfinite(ke))
    throw std::runtime_error("the kinetic energy became non-finite at t = " + std::to_string(sim_.time()) +
                             " tau (step " + std::to_string(sim_.step_count()) +
                             "): the simulation blew up (the step is unstable for these contact "
                             "parameters and run.dt_tau)");
  timeseries_.t.push_back(sim_.time());
  timeseries_.ke_per_particle.push_back(ke);
  timeseries_.vx_mean.push_back(mean_vx(sim_.particles()));
  // Each touching pair gives a contact to both spheres; a base contact
  // counts for the flowing sphere only.
  const PairStats& c = sim_.contacts();
  timeseries_.n_c.push_back(static_cast<double>(2 * c.flowing_contacts + c.base_contacts) /
                            n_flowing_);
  steady_.add(sim_.time(), ke);
}

void Runner::checkpoint_to(const std::string& path) const {
  if (path.empty()) return;
  RunCheckpoint cp;
  cp.spec_json = control_.spec_json;
  cp.box = sim_.box();
  cp.sim = sim_.state();
  cp.base_particles = base_particles_;
  cp.sample_begin = sample_begin_;
  cp.timeseries = timeseries_;
  cp.steady = steady_.state();
  if (sampling()) cp.observers = observers_.state();
  write_checkpoint(path, cp);
}

void Runner::report(const ProgressCallback& progress, Phase phase) {
  if (!progress) return;
  const double elapsed = seconds_since(stepping_start_);
  Progress pr;
  pr.phase = phase;
  pr.step = sim_.step_count();
  pr.total_steps = total_steps();
  pr.time = sim_.time();
  pr.steps_per_second = elapsed > 0.0 ? static_cast<double>(pr.step - first_step_) / elapsed : 0.0;
  pr.eta_seconds = pr.steps_per_second > 0.0
                       ? static_cast<double>(pr.total_steps - pr.step) / pr.steps_per_second
                       : 0.0;
  pr.ke_per_particle = sim_.kinetic_energy() / n_flowing_;
  pr.vx_mean = mean_vx(sim_.particles());
  const PairStats& c = sim_.contacts();
  pr.n_c = static_cast<double>(2 * c.flowing_contacts + c.base_contacts) / n_flowing_;
  pr.steady = steady_.steady();
  if (sampling()) observers_.fill_live(pr);
  progress(pr);
}

// The files a run leaves besides its results: the exact final state that
// --extend goes on from (not of a stopped run) and the final LAMMPS data.
void Runner::write_final_files(bool interrupted) const {
  if (!interrupted) checkpoint_to(control_.final_state_path);
  if (config_.write_final_data && !control_.final_data_path.empty())
    write_lammps_data(control_.final_data_path, sim_.box(), sim_.particles());
}

// What the steps so far give: the time series, the phases' lengths, the
// observers' statistics once sampling began, and the costs.
RunResults Runner::results(bool interrupted) const {
  RunResults res;
  res.interrupted = interrupted;
  res.timeseries = timeseries_;
  res.dt = dt_;
  res.t_col = config_.contact.collision_time();
  res.gamma_n = config_.contact.gamma_n;
  res.base_particles = base_particles_;
  res.steady_reached = steady_.steady();
  res.steady_time = steady_.steady_time();
  res.steps_equilibrate = sampling() ? sample_begin_ : sim_.step_count();
  res.steps_sample = sim_.step_count() - res.steps_equilibrate;
  if (sampling()) {
    observers_.finish(sim_, res);
    // Half a step below the first sample's time: times are sums of steps.
    res.drift = sampling_drift(timeseries_.t, timeseries_.ke_per_particle, timeseries_.vx_mean,
                               (static_cast<double>(sample_begin_) - 0.5) * dt_);
  }
  res.observer_seconds = observer_seconds_;
  res.wall_seconds = seconds_since(stepping_start_);
  res.stepping_seconds = res.wall_seconds - observer_seconds_;
  res.particle_steps_per_second =
      res.wall_seconds > 0.0
          ? n_flowing_ * static_cast<double>(sim_.step_count() - first_step_) / res.wall_seconds
          : 0.0;
  return res;
}

}  // namespace

namespace {

// The initial state: built from the geometry, or read from a LAMMPS data
// file that the geometry must describe.
ChuteState initial_state(const RunConfig& config) {
  if (config.initial_state_path.empty()) return build_chute(config.geometry);
  LammpsData data = read_lammps_data(config.initial_state_path, config.frozen_type);
  const ChuteGeometry& g = config.geometry;
  if (data.box.lx != g.base_length || data.box.ly != g.base_width ||
      static_cast<std::int64_t>(data.particles.flowing_count()) != g.flowing_particles)
    throw std::runtime_error(config.initial_state_path +
                             " no longer matches the job's geometry (base or sphere count)");
  return ChuteState{data.box, std::move(data.particles)};
}

}  // namespace

RunResults run_chute(const RunConfig& config, const ProgressCallback& progress,
                     const RunControl& control) {
  config.validate();
  const auto t0 = std::chrono::steady_clock::now();
  Runner runner(config, control, initial_state(config));
  RunResults res = runner.run(progress, false);
  // Building the scenario counts in the wall time.
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

RunResults resume_chute(const RunConfig& config, const ProgressCallback& progress,
                        const RunControl& control) {
  config.validate();
  RunCheckpoint cp = read_checkpoint(control.checkpoint_path);
  if (cp.spec_json != control.spec_json)
    throw CheckpointError("checkpoint " + control.checkpoint_path + " belongs to another job spec; refusing to resume");
  if (static_cast<std::int64_t>(cp.sim.particles.size()) - cp.base_particles !=
      config.geometry.flowing_particles)
    throw CheckpointError("checkpoint " + control.checkpoint_path + " holds a different number of flowing spheres");
  Runner runner(config, control, std::move(cp));
  return runner.run(progress, true);
}

RunResults extend_chute(const RunConfig& config, const ProgressCallback& progress,
                        const RunControl& control, const std::string& final_state_path) {
  config.validate();
  RunCheckpoint cp = read_checkpoint(final_state_path);
  if (static_cast<std::int64_t>(cp.sim.particles.size()) - cp.base_particles !=
      config.geometry.flowing_particles)
    throw std::runtime_error("final state " + final_state_path +
                             " holds a different number of flowing spheres");
  Runner runner(config, control, std::move(cp));
  runner.extend();
  // The trajectory goes on in the same file.
  return runner.run(progress, true);
}

RunResults run_chute(const RunConfig& config, const ProgressCallback& progress,
                     const std::atomic<bool>& stop, double progress_interval_seconds) {
  RunControl control;
  control.stop = &stop;
  control.progress_interval_seconds = progress_interval_seconds;
  return run_chute(config, progress, control);
}

}  // namespace chute
