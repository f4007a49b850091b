#include "core/chute_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>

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
  if (threads < 1 || threads > 1024)
    throw ValidationError("run.threads", std::to_string(threads), "[1, 1024]");
  require_positive("output.timeseries_interval_tau", timeseries_interval);
  require_positive("output.profile_interval_tau", profile_interval);
  require_in_range("output.slab_thickness_d", slab_thickness, 0.0, true, 100.0, false);
  require_positive("run.steady_window_tau", steady_window);
  require_in_range("run.steady_tolerance", steady_tolerance, 0.0, true, 1.0, false);
  require_in_range("output.bulk_lo_fraction", bulk_lo, 0.0, false, 1.0, true);
  require_in_range("output.bulk_hi_fraction", bulk_hi, bulk_lo, true, 1.0, false);  // > bulk_lo
  require_in_range("output.lifetime_bin_width", lifetime_bin_width, 0.0, true, 10.0, false);
  require_in_range("output.lifetime_linear_max", lifetime_linear_max, 10.0 * lifetime_bin_width,
                   false, 1e5, false);
  require_in_range("output.tau_l_density_threshold", tau_l_threshold, 0.0, true, 1.0, true);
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

RunResults run_chute(const RunConfig& config, const ProgressCallback& progress,
                     const std::atomic<bool>& stop, double progress_interval_seconds) {
  config.validate();
  using Clock = std::chrono::steady_clock;
  const auto wall_start = Clock::now();

  ChuteState scenario = build_chute(config.geometry);
  RunResults res;
  res.dt = config.effective_dt();
  res.t_col = config.contact.collision_time();
  res.gamma_n = config.contact.gamma_n;
  res.base_particles = static_cast<std::int64_t>(scenario.particles.size()) -
                       config.geometry.flowing_particles;

  SimulationOptions opt;
  opt.dt = res.dt;
  opt.skin = config.skin;
  opt.threads = config.threads;
  opt.gravity = chute_gravity(config.angle_deg);
  Simulation sim(std::move(scenario.particles), scenario.box, config.contact, opt);
  // Rates and ETA count stepping only, not building the scenario.
  const auto stepping_start = Clock::now();

  const std::int64_t n_eq = steps_for(config.equilibrate_time, res.dt);
  const std::int64_t n_sample = std::max<std::int64_t>(1, steps_for(config.sample_time, res.dt));
  const std::int64_t ts_every = interval_steps(config.timeseries_interval, res.dt);
  const double n_flowing = static_cast<double>(config.geometry.flowing_particles);
  const std::int64_t window_samples = std::max<std::int64_t>(
      1, std::llround(config.steady_window / (static_cast<double>(ts_every) * res.dt)));
  SteadyStateDetector steady(window_samples, config.steady_tolerance);
  ChuteObservers observers(config, sim.box(), res.t_col, res.dt);

  auto record = [&] {
    const double ke = sim.kinetic_energy() / n_flowing;
    res.timeseries.t.push_back(sim.time());
    res.timeseries.ke_per_particle.push_back(ke);
    res.timeseries.vx_mean.push_back(mean_vx(sim.particles()));
    // Each touching pair gives a contact to both spheres; a base contact
    // counts for the flowing sphere only.
    const PairStats& c = sim.contacts();
    res.timeseries.n_c.push_back(static_cast<double>(2 * c.flowing_contacts + c.base_contacts) /
                                 n_flowing);
    steady.add(sim.time(), ke);
  };

  Progress pr;
  std::int64_t sample_begin = -1;  // step at which sampling began
  auto total_now = [&] { return (sample_begin >= 0 ? sample_begin : n_eq) + n_sample; };
  auto report = [&](Phase phase) {
    const double elapsed = std::chrono::duration<double>(Clock::now() - stepping_start).count();
    pr.phase = phase;
    pr.step = sim.step_count();
    pr.total_steps = total_now();
    pr.time = sim.time();
    pr.steps_per_second = elapsed > 0.0 ? static_cast<double>(pr.step) / elapsed : 0.0;
    pr.eta_seconds = pr.steps_per_second > 0.0
                         ? static_cast<double>(pr.total_steps - pr.step) / pr.steps_per_second
                         : 0.0;
    pr.ke_per_particle = sim.kinetic_energy() / n_flowing;
    pr.vx_mean = mean_vx(sim.particles());
    const PairStats& c = sim.contacts();
    pr.n_c = static_cast<double>(2 * c.flowing_contacts + c.base_contacts) / n_flowing;
    pr.steady = steady.steady();
    if (sample_begin >= 0) observers.fill_live(pr);
    if (progress) progress(pr);
  };

  const auto report_every = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(progress_interval_seconds));
  // The first report waits one interval, when the rate means something.
  auto next_report = Clock::now() + report_every;
  double observer_seconds = 0.0;
  record();
  while (sample_begin < 0 || sim.step_count() < sample_begin + n_sample) {
    if (stop.load(std::memory_order_relaxed)) {
      res.interrupted = true;
      break;
    }
    if (sample_begin < 0 &&
        (sim.step_count() >= n_eq || (config.equilibrate_until_steady && steady.steady()))) {
      sample_begin = sim.step_count();
      observers.start(sim);
    }
    sim.step();
    const std::int64_t s = sim.step_count();
    if (s % ts_every == 0) record();
    if (sample_begin >= 0) {
      const auto t0 = Clock::now();
      observers.after_step(sim);
      observer_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    }
    if (Clock::now() >= next_report) {
      report(sample_begin >= 0 ? Phase::kSample : Phase::kEquilibrate);
      next_report = Clock::now() + report_every;
    }
  }

  res.steady_reached = steady.steady();
  res.steady_time = steady.steady_time();
  res.steps_equilibrate = sample_begin >= 0 ? sample_begin : sim.step_count();
  res.steps_sample = sim.step_count() - res.steps_equilibrate;
  if (sample_begin >= 0) observers.finish(sim, res);
  res.observer_seconds = observer_seconds;
  res.stepping_seconds = std::chrono::duration<double>(Clock::now() - stepping_start).count() -
                         observer_seconds;
  res.wall_seconds = std::chrono::duration<double>(Clock::now() - wall_start).count();
  res.particle_steps_per_second =
      res.wall_seconds > 0.0 ? n_flowing * static_cast<double>(sim.step_count()) / res.wall_seconds
                             : 0.0;
  report(Phase::kDone);
  return res;
}

}  // namespace chute
