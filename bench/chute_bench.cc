// chute_bench: the cost of stepping a dense chute flow, per thread count
// and per system size, from a LAMMPS data file of a flowing state (by
// default bench/chute36k.data.gz, the paper's 35,900 spheres on a 20 x 20
// base). The model and run parameters are those of
// bench/in.lammps_chute_bench, so the figures compare with LAMMPS'
// (bench/compare_lammps.sh). The production observables (contact
// lifetimes, depth profiles, stress: chute::ChuteObservers, as in `chute
// run`'s sampling phase) run inside the timed loop, after every step.
// The loop is the benchmark's own, not run_chute()'s (core/chute_run.h):
// the thread counts take turns in chunks of steps, which one run from
// start to end cannot do. It leaves out what the run loop adds between
// steps: a time-series sample every 0.1 tau and the stop and clock tests.
#include <malloc.h>
#include <sys/resource.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_state.h"
#include "bench/machine_ceiling.h"
#include "core/chute_builder.h"
#include "core/chute_observers.h"
#include "core/lammps_data.h"
#include "core/run_config.h"
#include "core/run_results.h"
#include "core/simulation.h"
#include "core/units.h"

namespace chute::bench {
namespace {

const char* const kUsage =
    "usage: chute_bench [--data PATH] [--steps N] [--warmup N] [--threads LIST] [--chunk C]\n"
    "                   [--replicate KxL | --crop SIDE] [--scaling] [--angle DEG] [--no-copies]\n"
    "                   [--law hooke|hertz]\n"
    "\n"
    "Times N steps (default 1000, after --warmup 50) of the chute state in PATH\n"
    "(a LAMMPS atom_style sphere data file, .gz or plain; default\n"
    "bench/chute36k.data.gz) for each thread count in LIST (e.g. 1,2; default\n"
    "1 to the number of hardware threads), from a fresh load each. The thread\n"
    "counts take turns, C steps at a time (default 100; 0: one after another).\n"
    "  --replicate KxL  tile the state K times in x and L times in y\n"
    "  --crop SIDE      keep the spheres with x, y < SIDE (a square sub-base)\n"
    "  --scaling        1 thread, sizes from ~4,000 to ~1,080,000 flowing spheres\n"
    "                   (crops and replicas), cost per particle-step against N\n"
    "  --max-replicas M with --scaling: replicas up to M copies (default 30: 5x6)\n"
    "  --angle DEG      chute inclination, default 23\n"
    "  --no-copies      skip the same-work ceiling: as many independent 1-thread\n"
    "                   copies of the run as the largest thread count, stepped\n"
    "                   at the same time, one per thread, taking turns with the rest\n"
    "  --law L          contact law: hooke (default; LAMMPS gran/hooke/history) or\n"
    "                   hertz (gran/hertz/history with kn and gamma_n twice chute's)\n";

struct Options {
  std::string data = CHUTE_BENCH_DEFAULT_DATA;
  std::int64_t steps = 1000, warmup = 50;
  std::int64_t chunk = 100;  // timed steps per turn when thread counts are interleaved
  std::vector<int> threads;
  int rep_x = 1, rep_y = 1;
  double crop = 0.0;  // 0: none
  bool scaling = false;
  bool copies = true;
  double angle = 23.0;
  ContactModel law = ContactModel::kHooke;
  int max_replicas = 30;
};

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

template <class T>
T parse_number(const std::string& flag, const std::string& s) {
  T v{};
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size())
    throw UsageError(flag + ": '" + s + "' is not a number");
  return v;
}

Options parse_options(int argc, char** argv) {
  Options o;
  for (int a = 1; a < argc; ++a) {
    const std::string flag = argv[a];
    auto value = [&]() -> std::string {
      if (a + 1 >= argc) throw UsageError(flag + " needs a value");
      return argv[++a];
    };
    if (flag == "-h" || flag == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (flag == "--data") {
      o.data = value();
    } else if (flag == "--steps") {
      o.steps = parse_number<std::int64_t>(flag, value());
      if (o.steps < 1) throw UsageError("--steps must be >= 1");
    } else if (flag == "--warmup") {
      o.warmup = parse_number<std::int64_t>(flag, value());
      if (o.warmup < 0) throw UsageError("--warmup must be >= 0");
    } else if (flag == "--chunk") {
      o.chunk = parse_number<std::int64_t>(flag, value());
      if (o.chunk < 0) throw UsageError("--chunk must be >= 0");
    } else if (flag == "--threads") {
      const std::string list = value();
      for (std::size_t pos = 0; pos <= list.size();) {
        const std::size_t comma = std::min(list.find(',', pos), list.size());
        const int t = parse_number<int>(flag, list.substr(pos, comma - pos));
        if (t < 1 || t > 1024) throw UsageError("--threads: " + std::to_string(t) + " is outside [1, 1024]");
        o.threads.push_back(t);
        pos = comma + 1;
      }
    } else if (flag == "--replicate") {
      const std::string kl = value();
      const std::size_t x = kl.find('x');
      if (x == std::string::npos) throw UsageError("--replicate wants KxL, e.g. 2x2");
      o.rep_x = parse_number<int>(flag, kl.substr(0, x));
      o.rep_y = parse_number<int>(flag, kl.substr(x + 1));
      if (o.rep_x < 1 || o.rep_y < 1) throw UsageError("--replicate: K and L must be >= 1");
    } else if (flag == "--crop") {
      o.crop = parse_number<double>(flag, value());
    } else if (flag == "--scaling") {
      o.scaling = true;
    } else if (flag == "--no-copies") {
      o.copies = false;
    } else if (flag == "--angle") {
      o.angle = parse_number<double>(flag, value());
    } else if (flag == "--law") {
      const std::string law = value();
      if (law == "hooke") {
        o.law = ContactModel::kHooke;
      } else if (law == "hertz") {
        o.law = ContactModel::kHertz;
      } else {
        throw UsageError("--law: '" + law + "' is not hooke or hertz");
      }
    } else if (flag == "--max-replicas") {
      o.max_replicas = parse_number<int>(flag, value());
      if (o.max_replicas < 1 || o.max_replicas > 100) throw UsageError("--max-replicas must be in [1, 100]");
    } else {
      throw UsageError("unknown option '" + flag + "' (see --help)");
    }
  }
  if (o.crop > 0.0 && (o.rep_x > 1 || o.rep_y > 1))
    throw UsageError("--crop and --replicate exclude each other");
  if (o.threads.empty()) {
    const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    for (int t = 1; t <= hw; ++t) o.threads.push_back(t);
  }
  return o;
}

// The model of bench/in.lammps_chute_bench (pair gran/hooke/history with
// dampflag 0: no tangential damping; or gran/hertz/history, whose kn and
// gamma_n are twice these: docs/model.md).
ContactParams bench_contact(ContactModel law) {
  ContactParams c;
  c.model = law;
  c.kn = 2e5;
  c.gamma_n = 50.0;
  c.kt_over_kn = 2.0 / 7.0;
  c.gamma_t = 0.0;
  c.mu = 0.5;
  return c;
}

// The run configuration whose observers the benchmark runs: the
// production defaults (profiles every 0.05 tau, 1 d slabs, lifetimes of
// every contact) with the benchmark's model and angle.
RunConfig bench_run_config(ContactModel law, double angle_deg, std::size_t flowing, double dt) {
  RunConfig cfg;
  cfg.contact = bench_contact(law);
  cfg.angle_deg = angle_deg;
  cfg.dt = dt;
  cfg.geometry.flowing_particles = static_cast<std::int64_t>(flowing);
  return cfg;
}

// Resident memory from /proc/self/status, bytes ("VmRSS", "VmHWM").
double proc_status_bytes(const char* key) {
  std::ifstream in("/proc/self/status");
  const std::string prefix = std::string(key) + ":";
  for (std::string line; std::getline(in, line);)
    if (line.rfind(prefix, 0) == 0) return 1024.0 * std::stod(line.substr(prefix.size()));
  return 0.0;
}

// Resets VmHWM to the current RSS (Linux: "5" > /proc/self/clear_refs), so
// that each measurement sees its own peak; false where not allowed.
bool reset_peak_rss() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  out.flush();
  return static_cast<bool>(out);
}

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Load {
  Box box;
  Particles particles;
  std::int64_t removed = 0;
};

Load load_state(const std::string& path, int rep_x, int rep_y, double crop_side) {
  LammpsData d = read_lammps_data(path, 2);
  Load out;
  if (crop_side > 0.0) {
    BenchState s = crop(d.box, d.particles, crop_side);
    out = {s.box, std::move(s.particles), s.removed};
  } else if (rep_x > 1 || rep_y > 1) {
    BenchState s = replicate(d.box, d.particles, rep_x, rep_y);
    out = {s.box, std::move(s.particles), 0};
  } else {
    out = {d.box, std::move(d.particles), 0};
  }
  return out;
}

double max_overlap(const Simulation& sim) {
  const NeighborList& list = sim.neighbors();
  const Particles& p = sim.particles();
  double worst = 0.0;
  for (std::size_t i = 0; i < list.rows(); ++i)
    for (std::uint32_t k = list.row_begin(i); k < list.row_end(i); ++k)
      worst = std::max(worst, units::kDiameter - norm(sim.box().delta(p.x[i], p.x[list.neighbor(k)])));
  return worst;
}

double mean_vx(const Particles& p) {
  double s = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.frozen[i]) s += p.v[i].x;
  return s / static_cast<double>(std::max<std::size_t>(1, p.flowing_count()));
}

struct Measurement {
  int threads = 1;
  std::size_t atoms = 0, flowing = 0;
  std::int64_t steps = 0, removed = 0;
  double lx = 0.0, ly = 0.0;
  double wall = 0.0;
  double cpu = 0.0;  // process CPU time (all threads, user + system) over the timed steps
  StepTimings t;  // over the timed steps
  double observe = 0.0;  // wall time in ChuteObservers::after_step
  std::int64_t lifetimes = 0;  // completed bulk contacts the observers saw
  double contacts_per_sphere = 0.0, pairs_per_sphere = 0.0, steps_per_rebuild = 0.0;
  double peak_bytes_per_sphere = 0.0, live_bytes_per_sphere = 0.0;
  double ke_start = 0.0, ke_end = 0.0, vx_start = 0.0, vx_end = 0.0;
  double overlap_start = 0.0, overlap_end = 0.0;

  double ns_per_particle_step() const {
    return 1e9 * wall / (static_cast<double>(flowing) * static_cast<double>(steps));
  }
};

// One fresh load of the state and its warm-up, then timed steps in one
// go (run()) or in chunks interleaved with other runs (chunk()), then
// finish(). Memory: the resident set after loading and warming up less the
// one before loading ('live'), and the peak over loading and warm-up from
// just after loading (so that the loader's transient text buffers do not
// count; 'peak').
class BenchRun {
 public:
  BenchRun(const Options& o, int threads, int rep_x, int rep_y, double crop_side) {
    malloc_trim(0);  // hand back what earlier runs freed, for a clean baseline
    const double rss_before = proc_status_bytes("VmRSS");
    Load state = load_state(o.data, rep_x, rep_y, crop_side);
    malloc_trim(0);
    reset_peak_rss();
    m_.threads = threads;
    m_.atoms = state.particles.size();
    m_.flowing = state.particles.flowing_count();
    m_.removed = state.removed;
    m_.lx = state.box.lx;
    m_.ly = state.box.ly;
    SimulationOptions so;
    so.dt = 1e-4;
    so.skin = 0.1;  // LAMMPS: neighbor 0.1 bin
    so.threads = threads;
    so.gravity = chute_gravity(o.angle);
    const RunConfig cfg = bench_run_config(o.law, o.angle, m_.flowing, so.dt);
    observers_ = std::make_unique<ChuteObservers>(cfg, state.box, cfg.contact.collision_time(), so.dt);
    sim_ = std::make_unique<Simulation>(std::move(state.particles), state.box, cfg.contact, so);
    const double flowing = static_cast<double>(m_.flowing);
    m_.overlap_start = max_overlap(*sim_);
    m_.ke_start = sim_->kinetic_energy() / flowing;
    m_.vx_start = mean_vx(sim_->particles());
    sim_->run(o.warmup);
    observers_->start(*sim_);
    t0_ = sim_->timings();
    builds0_ = sim_->neighbors().build_count();
    m_.peak_bytes_per_sphere = (proc_status_bytes("VmHWM") - rss_before) / static_cast<double>(m_.atoms);
    m_.live_bytes_per_sphere = (proc_status_bytes("VmRSS") - rss_before) / static_cast<double>(m_.atoms);
  }

  // `steps` timed steps with the observers after each; returns their wall time.
  double chunk(std::int64_t steps) {
    using Clock = std::chrono::steady_clock;
    const double cpu0 = cpu_seconds();
    const auto start = Clock::now();
    for (std::int64_t s = 0; s < steps; ++s) {
      sim_->step();
      const auto t_obs = Clock::now();
      observers_->after_step(*sim_);
      m_.observe += std::chrono::duration<double>(Clock::now() - t_obs).count();
      contacts_ += static_cast<double>(2 * sim_->contacts().flowing_contacts + sim_->contacts().base_contacts);
    }
    const double wall = std::chrono::duration<double>(Clock::now() - start).count();
    m_.wall += wall;
    m_.cpu += cpu_seconds() - cpu0;
    m_.steps += steps;
    return wall;
  }

  const Measurement& finish() {
    Progress live;
    observers_->fill_live(live);
    m_.lifetimes = live.lifetimes;
    const StepTimings& t1 = sim_->timings();
    m_.t = {t1.integrate - t0_.integrate, t1.neighbor - t0_.neighbor, t1.pair - t0_.pair};
    const std::int64_t builds = sim_->neighbors().build_count() - builds0_;
    m_.steps_per_rebuild = builds > 0 ? static_cast<double>(m_.steps) / static_cast<double>(builds) : 0.0;
    m_.contacts_per_sphere = contacts_ / (static_cast<double>(m_.steps) * static_cast<double>(m_.flowing));
    m_.pairs_per_sphere =
        static_cast<double>(sim_->neighbors().pair_count()) / static_cast<double>(m_.atoms);
    m_.overlap_end = max_overlap(*sim_);
    m_.ke_end = sim_->kinetic_energy() / static_cast<double>(m_.flowing);
    m_.vx_end = mean_vx(sim_->particles());
    return m_;
  }

 private:
  Measurement m_;
  std::unique_ptr<ChuteObservers> observers_;
  std::unique_ptr<Simulation> sim_;
  StepTimings t0_;
  std::int64_t builds0_ = 0;
  double contacts_ = 0.0;
};

// Frees a finished run and sets m's memory after the timed steps: what the
// process hands back (see print_memory_note()).
void free_run(std::unique_ptr<BenchRun>& run, Measurement& m) {
  const double before = proc_status_bytes("VmRSS");
  run.reset();
  malloc_trim(0);
  m.live_bytes_per_sphere = (before - proc_status_bytes("VmRSS")) / static_cast<double>(m.atoms);
  m.peak_bytes_per_sphere = std::max(m.peak_bytes_per_sphere, m.live_bytes_per_sphere);
}

std::string format_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

void print_header(const Options& o, const std::string& what) {
  // Loaded once here, so that a bad file fails before any output.
  const LammpsData d = read_lammps_data(o.data, 2);
  const std::string variant =
      o.scaling    ? "crops and replicas of it below"
      : o.crop > 0 ? "cropped to " + format_g(o.crop) + " x " + format_g(o.crop) + " d"
                   : std::to_string(o.rep_x) + "x" + std::to_string(o.rep_y) + " copies of it";
  std::printf(
      "# chute_bench (chute %s): %s\n"
      "# state: %s: %zu spheres, %zu flowing, base %g x %g d (%s)\n"
      "# model: %s with tangential history, kn 2e5 mg/d, kt = 2kn/7, gamma_n 50/tau, "
      "gamma_t 0, mu 0.5;\n#   theta %g deg, dt 1e-4 tau, skin 0.1 d (as bench/in.lammps_chute_bench%s)\n"
      "# observables: chute::ChuteObservers after every timed step (contact lifetimes of every\n"
      "#   ended contact, depth profiles and stress every 0.05 tau), as in a run's sampling phase\n"
      "# CPU: %s, %u hardware threads; warm-up %lld steps before each timed run\n",
      CHUTE_VERSION, what.c_str(), o.data.c_str(), d.particles.size(),
      d.particles.flowing_count(), d.box.lx, d.box.ly, variant.c_str(),
      o.law == ContactModel::kHertz ? "Hertzian" : "Hookean", o.angle,
      o.law == ContactModel::kHertz ? " -var law hertz: LAMMPS kn 4e5, gamma_n 100" : "",
      cpu_model().c_str(), std::thread::hardware_concurrency(),
      static_cast<long long>(o.warmup));
}

void print_memory_note(bool hwm_reset) {
  std::printf(
      "# B/sph: resident memory per sphere (all spheres, base included) of each run: 'live', what\n"
      "#   the process hands back when the run is freed after its timed steps; 'peak', the larger\n"
      "#   of that and the peak (VmHWM, reset just after loading, so that the loader's transient\n"
      "#   buffers do not count) over loading and warm-up above the RSS before loading.%s\n",
      hwm_reset ? "" : " VmHWM could not be reset: peaks are cumulative.");
}

int run_threads(const Options& o) {
  print_header(o, "thread scaling");
  const bool hwm_reset = reset_peak_rss();
  std::printf("# every run is loaded and warmed up, then the runs take turns, %lld timed steps at a time\n"
              "#   (order reversed every round), so that a drifting machine load weighs on them alike\n",
              static_cast<long long>(o.chunk > 0 ? std::min(o.chunk, o.steps) : o.steps));
  std::printf("# time split of the timed loop's wall time: integrate, neighbour (check+rebuild),\n"
              "#   pair (Simulation::timings()), obs (ChuteObservers::after_step), other (the rest)\n");
  std::printf("# contacts/sph = (2 flowing-flowing + flowing-base contacts) / flowing, "
              "averaged over the timed steps; pairs/sph = Verlet-list pairs (within 1.1 d) / all spheres\n");
  print_memory_note(hwm_reset);
  std::printf("# cpu/wall: process CPU time over wall time in the timed steps; below the thread\n"
              "#   count when the cores were shared with other work (a waiting thread spins 10-400 us, then sleeps)\n");
  std::printf("%7s %8s %6s %8s %8s %10s %9s %6s %6s %6s %6s %6s %9s %9s %8s %7s %7s %8s\n",
              "threads", "flowing", "steps", "wall_s", "steps/s", "psteps/s", "ns/pstep", "integ%",
              "neigh%", "pair%", "obs%", "other%", "contacts", "pairs", "steps/rb", "peakB", "liveB",
              "cpu/wall");
  // Every run is loaded and warmed up first, then their timed steps are
  // interleaved in chunks (ABBA: the order reverses every round), so that
  // the machine's load, which on a shared host drifts by tens of per cent
  // over seconds, weighs on every thread count alike and the ratios
  // between them are fair.
  std::vector<std::unique_ptr<BenchRun>> runs;
  for (int t : o.threads) runs.push_back(std::make_unique<BenchRun>(o, t, o.rep_x, o.rep_y, o.crop));
  const int most = *std::max_element(o.threads.begin(), o.threads.end());
  const auto one = std::find(o.threads.begin(), o.threads.end(), 1);
  const auto widest = std::find(o.threads.begin(), o.threads.end(), most);
  // The same-work ceiling: `most` independent 1-thread copies of the run,
  // one per thread, stepped at the same time. What they get over one copy
  // alone is what this machine gives this very work (its memory traffic
  // and all) when nothing is shared, which the thread scaling is to be
  // read against (the compute loop's ceiling below has no memory traffic).
  std::vector<std::unique_ptr<BenchRun>> copies;
  if (o.copies && most >= 2 && one != o.threads.end())
    for (int k = 0; k < most; ++k) copies.push_back(std::make_unique<BenchRun>(o, 1, o.rep_x, o.rep_y, o.crop));
  auto step_copies = [&copies](std::int64_t steps) {
    const auto start = std::chrono::steady_clock::now();
    std::vector<std::thread> team;
    for (auto& c : copies) team.emplace_back([&c, steps] { c->chunk(steps); });
    for (std::thread& t : team) t.join();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  // Per round: the wall time of each run's chunk, and of the copies'.
  std::vector<std::vector<double>> walls(runs.size() + 1);
  const std::int64_t chunk = o.chunk > 0 ? o.chunk : o.steps;
  const std::size_t turns = runs.size() + (copies.empty() ? 0 : 1);
  for (std::int64_t done = 0, round = 0; done < o.steps; done += chunk, ++round) {
    const std::int64_t steps = std::min(chunk, o.steps - done);
    for (std::size_t k = 0; k < turns; ++k) {
      const std::size_t j = round % 2 ? turns - 1 - k : k;
      walls[j].push_back(j < runs.size() ? runs[j]->chunk(steps) : step_copies(steps));
    }
  }
  copies.clear();
  malloc_trim(0);  // so that what the copies held is not counted as a run's below
  std::vector<Measurement> rows;
  for (auto& run : runs) rows.push_back(run->finish());
  // Each run's memory after its timed steps: what the process hands back
  // when it is freed (last loaded first; the copies went before).
  for (std::size_t k = runs.size(); k-- > 0;) free_run(runs[k], rows[k]);
  for (const Measurement& m : rows) {
    const double other = m.wall - m.t.integrate - m.t.neighbor - m.t.pair - m.observe;
    std::printf("%7d %8zu %6lld %8.3f %8.1f %10.4g %9.1f %6.1f %6.1f %6.1f %6.1f %6.1f %9.3f %9.3f %8.1f %7.0f %7.0f %8.2f\n",
                m.threads, m.flowing, static_cast<long long>(m.steps), m.wall,
                static_cast<double>(m.steps) / m.wall,
                static_cast<double>(m.flowing) * static_cast<double>(m.steps) / m.wall,
                m.ns_per_particle_step(), 100 * m.t.integrate / m.wall, 100 * m.t.neighbor / m.wall,
                100 * m.t.pair / m.wall, 100 * m.observe / m.wall, 100 * other / m.wall,
                m.contacts_per_sphere, m.pairs_per_sphere,
                m.steps_per_rebuild, m.peak_bytes_per_sphere, m.live_bytes_per_sphere, m.cpu / m.wall);
    std::fflush(stdout);
  }
  if (!walls.back().empty() && widest != one) {
    // Ratios within each round only: rounds are seconds apart, and the
    // machine's speed drifts more than that between them.
    const std::vector<double>& w1 = walls[static_cast<std::size_t>(one - o.threads.begin())];
    const std::vector<double>& wn = walls[static_cast<std::size_t>(widest - o.threads.begin())];
    std::vector<double> copies_ratio, threads_ratio;
    for (std::size_t r = 0; r < w1.size(); ++r) {
      copies_ratio.push_back(most * w1[r] / walls.back()[r]);
      threads_ratio.push_back(w1[r] / wn[r]);
    }
    const Ceiling c = summarize(copies_ratio), t = summarize(threads_ratio);
    std::printf("# same-work ceiling: %d independent 1-thread copies of this run at the same time did %.2f times\n"
                "#   (rounds %.2f-%.2f) the steps of one alone; the %d-thread run did %.2f times (rounds %.2f-%.2f)\n"
                "#   the 1-thread run's, over the same %zu rounds of %lld steps\n",
                most, c.median, c.lo, c.hi, most, t.median, t.lo, t.hi, w1.size(),
                static_cast<long long>(std::min(chunk, o.steps)));
  }
  if (most >= 2) {
    const Ceiling c = measure_ceiling(most);
    std::printf("# machine ceiling: a compute loop that shares nothing does %.2f times (rounds %.2f-%.2f) "
                "the work on %d threads that it does on 1\n",
                c.median, c.lo, c.hi, most);
  }
  const Measurement& m = rows.front();
  std::printf("# state check (%d thread run): KE per flowing sphere %.4g -> %.4g mg d, mean vx %.4g -> "
              "%.4g sqrt(gd), largest overlap %.3g -> %.3g d;\n#   the observers saw %lld completed bulk "
              "contact lifetimes\n",
              m.threads, m.ke_start, m.ke_end, m.vx_start, m.vx_end, m.overlap_start, m.overlap_end,
              static_cast<long long>(m.lifetimes));
  if (m.removed > 0)
    std::printf("# crop removed %lld flowing spheres that overlapped across the new seam\n",
                static_cast<long long>(m.removed));
  return 0;
}

int run_scaling(const Options& o) {
  print_header(o, "cost per particle-step against system size, 1 thread");
  const bool hwm_reset = reset_peak_rss();
  std::printf("# sizes: square crops of the loaded base (not periodic-consistent at the cut:\n"
              "#   flowing spheres overlapping across the new seam are removed, nothing is relaxed;\n"
              "#   the crops loosen quickly, see the contacts column) and KxL replicas; steps scaled to ~%lld x 35,900 particle-steps per size\n"
              "#   (at least 200 steps, about 3 list rebuilds)\n",
              static_cast<long long>(o.steps));
  print_memory_note(hwm_reset);
  std::printf("%-14s %8s %8s %6s %8s %9s %10s %6s %9s %9s %7s %7s %7s %8s\n", "state",
              "base_d", "flowing", "steps", "wall_s", "ns/pstep", "psteps/s", "obs%", "contacts",
              "pairs", "peakB", "liveB", "removed", "cpu/wall");
  struct Size {
    double crop;
    int kx, ky;
  };
  const Size sizes[] = {{7, 1, 1}, {10, 1, 1}, {14, 1, 1}, {0, 1, 1}, {0, 2, 1}, {0, 2, 2},
                        {0, 3, 3}, {0, 4, 4}, {0, 5, 6}};
  std::vector<double> replica_ns;
  for (const Size& s : sizes) {
    if (s.kx * s.ky > o.max_replicas) continue;
    // Roughly constant work per size: fewer steps for bigger systems.
    const double n_est = 35900.0 * (s.crop > 0 ? s.crop * s.crop / 400.0 : s.kx * s.ky);
    const auto steps = static_cast<std::int64_t>(std::clamp(
        std::round(static_cast<double>(o.steps) * 35900.0 / n_est),
        std::min(200.0, static_cast<double>(o.steps)), 10.0 * static_cast<double>(o.steps)));
    auto run = std::make_unique<BenchRun>(o, 1, s.kx, s.ky, s.crop);
    run->chunk(steps);
    Measurement m = run->finish();
    free_run(run, m);
    const std::string label = s.crop > 0 ? "crop " + std::to_string(static_cast<int>(s.crop))
                                         : "replicate " + std::to_string(s.kx) + "x" + std::to_string(s.ky);
    std::printf("%-14s %3.0fx%-4.0f %8zu %6lld %8.3f %9.1f %10.4g %6.1f %9.3f %9.3f %7.0f %7.0f %7lld %8.2f\n",
                label.c_str(), m.lx, m.ly, m.flowing, static_cast<long long>(m.steps), m.wall,
                m.ns_per_particle_step(),
                static_cast<double>(m.flowing) * static_cast<double>(m.steps) / m.wall,
                100 * m.observe / m.wall, m.contacts_per_sphere, m.pairs_per_sphere, m.peak_bytes_per_sphere,
                m.live_bytes_per_sphere, static_cast<long long>(m.removed), m.cpu / m.wall);
    std::fflush(stdout);
    if (s.crop == 0) replica_ns.push_back(m.ns_per_particle_step());
  }
  if (replica_ns.size() >= 2) {
    const auto [lo, hi] = std::minmax_element(replica_ns.begin(), replica_ns.end());
    std::printf("# replicas (dense, the same state tiled): ns/pstep %.1f to %.1f, largest/smallest %.2f, "
                "largest/1x1 %.2f\n",
                *lo, *hi, *hi / *lo, replica_ns.back() / replica_ns.front());
  }
  return 0;
}

}  // namespace
}  // namespace chute::bench

int main(int argc, char** argv) {
  using namespace chute::bench;
  try {
    const Options o = parse_options(argc, argv);
    return o.scaling ? run_scaling(o) : run_threads(o);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "chute_bench: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "chute_bench: error: %s\n", e.what());
    return 1;
  }
}
