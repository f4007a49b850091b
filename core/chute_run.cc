#include "core/chute_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "core/checkpoint.h"
#include "core/lammps_data.h"
#include "core/lammps_dump.h"
#include "core/chute_observers.h"
#include "core/steady_state.h"
#include "core/simulation.h"
#include "core/validation_error.h"

namespace chute {

const char* phase_name(Phase phase) {
  switch (phase) {
    case Phase::kEquilibrate: return "equilibrate";
    case Phase::kSample: return "sample";
    case Phase::kDone: return "done";
  }
  return "unknown";
}

void RunConfig::validate() const {
  geometry.validate();
  if (!initial_state_path.empty() && frozen_type < 1)
    throw ValidationError("geometry.lammps_frozen_type", std::to_string(frozen_type), "[1, inf)");
  contact.validate();
  require_in_range("angle_deg", angle_deg, 0.0, false, 90.0, true);
  require_non_negative("run.dt_tau", dt);
  if (dt > 0.0 && dt > 0.5 * contact.collision_time())
    throw ValidationError("run.dt_tau", format_number(dt),
                          "[0, " + format_number(0.5 * contact.collision_time()) +
                              "] (0 = automatic; at most t_col/2 to resolve a collision)");
  require_non_negative("run.equilibrate_tau", equilibrate_time);
  require_positive("run.sample_tau", sample_time);
  require_in_range("run.skin_d", skin, 0.0, true, 0.5, false);
  require_in_range("run.threads", threads, 1, 1024);
  require_positive("output.timeseries_interval_tau", timeseries_interval);
  require_positive("output.profile_interval_tau", profile_interval);
  require_in_range("output.slab_thickness_d", slab_thickness, 0.0, true, 100.0, false);
  require_positive("run.steady_window_tau", steady_window);
  require_non_negative("run.checkpoint_interval_tau", checkpoint_interval);
  require_non_negative("output.dump_interval_tau", dump_interval);
  require_in_range("run.steady_tolerance", steady_tolerance, 0.0, true, 1.0, false);
  require_in_range("run.steady_windows", steady_windows, 2, 64);
  require_in_range("output.bulk_lo_fraction", bulk_lo, 0.0, false, 1.0, true);
  require_in_range("output.bulk_hi_fraction", bulk_hi, bulk_lo, true, 1.0, false);  // > bulk_lo
  require_in_range("output.lifetime_bin_width", lifetime_bin_width, 0.0, true, 10.0, false);
  require_in_range("output.lifetime_linear_max", lifetime_linear_max, 10.0 * lifetime_bin_width,
                   false, 1e5, false);
  require_in_range("output.tau_l_density_threshold", tau_l_threshold, 0.0, true, 1.0, true);
  require_in_range("output.rheology_stretches", rheology_stretches, 2, 64);
}

namespace {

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

}  // namespace

namespace {

// One run, fresh or resumed: the simulation, its observers and the run
// loop's own state, which together are exactly what a checkpoint holds.
class Runner {
 public:
  Runner(const RunConfig& config, const RunControl& control, ChuteState scenario)
      : config_(config),
        control_(control),
        dt_(config.effective_dt()),
        n_flowing_(static_cast<double>(config.geometry.flowing_particles)),
        sim_(std::move(scenario.particles), scenario.box, config.contact, options()),
        steady_(window_samples(), config.steady_tolerance, config.steady_windows),
        observers_(config, scenario.box, config.contact.collision_time(), dt_) {
    base_particles_ =
        static_cast<std::int64_t>(sim_.particles().size()) - config.geometry.flowing_particles;
    record();
  }

  Runner(const RunConfig& config, const RunControl& control, RunCheckpoint cp)
      : config_(config),
        control_(control),
        dt_(config.effective_dt()),
        n_flowing_(static_cast<double>(config.geometry.flowing_particles)),
        sim_(std::move(cp.sim), cp.box, config.contact, options()),
        steady_(window_samples(), config.steady_tolerance, config.steady_windows),
        observers_(config, cp.box, config.contact.collision_time(), dt_),
        base_particles_(cp.base_particles),
        sample_begin_(cp.sample_begin),
        timeseries_(std::move(cp.timeseries)) {
    steady_.restore(cp.steady);
    if (sample_begin_ >= 0) observers_.restore(cp.observers, sim_);
  }

  RunResults run(const ProgressCallback& progress, bool resumed);

  // An extension of a finished run: checks that config samples longer and
  // lays the stretches over the steps still to come.
  void extend() {
    if (sample_begin_ < 0)
      throw std::runtime_error("the state is not a finished run's (it never began sampling)");
    const std::int64_t done = sim_.step_count() - sample_begin_;
    const std::int64_t n_sample = std::max<std::int64_t>(1, steps_for(config_.sample_time, dt_));
    if (n_sample <= done)
      throw ValidationError("run.sample_tau", format_number(config_.sample_time),
                            "more than the " + format_number(static_cast<double>(done) * dt_) +
                                " tau already sampled");
    observers_.restart_stretches(sim_.step_count(), n_sample - done);
  }

 private:
  SimulationOptions options() const {
    SimulationOptions opt;
    opt.dt = dt_;
    opt.skin = config_.skin;
    opt.threads = config_.threads;
    opt.gravity = chute_gravity(config_.angle_deg);
    return opt;
  }
  std::int64_t ts_every() const { return interval_steps(config_.timeseries_interval, dt_); }
  std::int64_t window_samples() const {
    return std::max<std::int64_t>(
        1, std::llround(config_.steady_window / (static_cast<double>(ts_every()) * dt_)));
  }
  void record();
  void checkpoint() const { checkpoint_to(control_.checkpoint_path); }
  void checkpoint_to(const std::string& path) const;
  void report(const ProgressCallback& progress, Phase phase, std::int64_t total);

  RunConfig config_;
  RunControl control_;
  double dt_, n_flowing_;
  Simulation sim_;
  SteadyStateDetector steady_;
  ChuteObservers observers_;
  std::int64_t base_particles_ = 0;
  std::int64_t sample_begin_ = -1;  // step at which sampling began
  TimeSeries timeseries_;
  using Clock = std::chrono::steady_clock;
  Clock::time_point stepping_start_ = Clock::now();
  std::int64_t first_step_ = 0;  // of this process, for the rate
};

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
  if (sample_begin_ >= 0) cp.observers = observers_.state();
  write_checkpoint(path, cp);
}

void Runner::report(const ProgressCallback& progress, Phase phase, std::int64_t total) {
  if (!progress) return;
  const double elapsed = std::chrono::duration<double>(Clock::now() - stepping_start_).count();
  Progress pr;
  pr.phase = phase;
  pr.step = sim_.step_count();
  pr.total_steps = total;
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
  if (sample_begin_ >= 0) observers_.fill_live(pr);
  progress(pr);
}

RunResults Runner::run(const ProgressCallback& progress, bool resumed) {
  const auto wall_start = Clock::now();
  // A resumed run appends to the trajectory it had written.
  std::optional<LammpsDumpWriter> dump;
  const std::int64_t every_dump =
      config_.dump_interval > 0.0 && !control_.dump_path.empty()
          ? interval_steps(config_.dump_interval, dt_)
          : 0;
  if (every_dump > 0) {
    dump.emplace(control_.dump_path, resumed);
    if (!resumed) dump->write(sim_.step_count(), sim_.box(), sim_.particles());
  }
  stepping_start_ = wall_start;
  first_step_ = sim_.step_count();
  const std::int64_t n_eq = steps_for(config_.equilibrate_time, dt_);
  const std::int64_t n_sample = std::max<std::int64_t>(1, steps_for(config_.sample_time, dt_));
  const std::int64_t every_ts = ts_every();
  const std::int64_t every_cp = config_.checkpoint_interval > 0.0
                                    ? interval_steps(config_.checkpoint_interval, dt_)
                                    : 0;
  auto total_now = [&] { return (sample_begin_ >= 0 ? sample_begin_ : n_eq) + n_sample; };

  RunResults res;
  const auto report_every = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(control_.progress_interval_seconds));
  // The first report waits one interval, when the rate means something.
  auto next_report = Clock::now() + report_every;
  const bool wall_cp = control_.checkpoint_wall_seconds > 0.0 && !control_.checkpoint_path.empty();
  const auto wall_cp_every = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(wall_cp ? control_.checkpoint_wall_seconds : 0.0));
  auto next_wall_cp = Clock::now() + wall_cp_every;
  double observer_seconds = 0.0;
  while (sample_begin_ < 0 || sim_.step_count() < sample_begin_ + n_sample) {
    const bool asked = control_.stop && control_.stop->load(std::memory_order_relaxed);
    if (asked || (control_.stop_after_step >= 0 && sim_.step_count() >= control_.stop_after_step)) {
      res.interrupted = true;
      checkpoint();
      break;
    }
    if (sample_begin_ < 0 &&
        (sim_.step_count() >= n_eq || (config_.equilibrate_until_steady && steady_.steady()))) {
      sample_begin_ = sim_.step_count();
      observers_.start(sim_);
    }
    sim_.step();
    const std::int64_t s = sim_.step_count();
    if (s % every_ts == 0) record();
    if (sample_begin_ >= 0) {
      const auto t0 = Clock::now();
      observers_.after_step(sim_);
      observer_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    }
    // One clock read a step serves both wall-time tests.
    const auto now = Clock::now();
    if ((every_cp > 0 && s % every_cp == 0) || (wall_cp && now >= next_wall_cp)) {
      checkpoint();
      next_wall_cp = Clock::now() + wall_cp_every;
    }
    if (every_dump > 0 && s % every_dump == 0) dump->write(s, sim_.box(), sim_.particles());
    if (now >= next_report) {
      report(progress, sample_begin_ >= 0 ? Phase::kSample : Phase::kEquilibrate, total_now());
      next_report = Clock::now() + report_every;
    }
  }

  // Before finish(): the state the loop would go on from, for --extend.
  if (!res.interrupted) checkpoint_to(control_.final_state_path);
  if (config_.write_final_data && !control_.final_data_path.empty())
    write_lammps_data(control_.final_data_path, sim_.box(), sim_.particles());
  res.timeseries = timeseries_;
  res.dt = dt_;
  res.t_col = config_.contact.collision_time();
  res.gamma_n = config_.contact.gamma_n;
  res.base_particles = base_particles_;
  res.steady_reached = steady_.steady();
  res.steady_time = steady_.steady_time();
  res.steps_equilibrate = sample_begin_ >= 0 ? sample_begin_ : sim_.step_count();
  res.steps_sample = sim_.step_count() - res.steps_equilibrate;
  if (sample_begin_ >= 0) {
    observers_.finish(sim_, res);
    // Half a step below the first sample's time: times are sums of steps.
    res.drift = sampling_drift(timeseries_.t, timeseries_.ke_per_particle, timeseries_.vx_mean,
                               (static_cast<double>(sample_begin_) - 0.5) * dt_);
  }
  res.observer_seconds = observer_seconds;
  res.stepping_seconds =
      std::chrono::duration<double>(Clock::now() - stepping_start_).count() - observer_seconds;
  res.wall_seconds = std::chrono::duration<double>(Clock::now() - wall_start).count();
  res.particle_steps_per_second =
      res.wall_seconds > 0.0
          ? n_flowing_ * static_cast<double>(sim_.step_count() - first_step_) / res.wall_seconds
          : 0.0;
  report(progress, Phase::kDone, total_now());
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
    throw std::runtime_error("checkpoint " + control.checkpoint_path +
                             " belongs to another job spec; refusing to resume");
  if (static_cast<std::int64_t>(cp.sim.particles.size()) - cp.base_particles !=
      config.geometry.flowing_particles)
    throw std::runtime_error("checkpoint " + control.checkpoint_path +
                             " holds a different number of flowing spheres");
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
