#include "core/simulation.h"

#include <algorithm>
#include <chrono>
#include <thread>

#include "core/contact_law.h"
#include "core/units.h"

namespace chute {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
}  // namespace

Simulation::Simulation(Particles particles, const Box& box, const ContactParams& contact,
                       const SimulationOptions& options)
    : p_(std::move(particles)), box_(box), opt_(options), pair_(contact), list_(options.skin) {
  if (sort_every() > 0) {
    for (Vec3& x : p_.x) x = box_.wrap(x);
    sort_spatially();
  }
  refresh();
}

Simulation::Simulation(State state, const Box& box, const ContactParams& contact,
                       const SimulationOptions& options)
    : p_(std::move(state.particles)),
      box_(box),
      opt_(options),
      pair_(contact),
      list_(options.skin),
      stats_(state.contacts),
      step_(state.step) {
  list_.build(p_, box_, team());
  for (const State::Contact& c : state.open_contacts)
    if (!list_.set_history(c.i, c.j, c.history))
      throw std::invalid_argument("Simulation: a saved contact is not within the neighbour cutoff");
}

Simulation::State Simulation::state() const {
  State s;
  s.particles = p_;
  s.step = step_;
  s.contacts = stats_;
  for (std::uint32_t i = 0; i < list_.rows(); ++i)
    for (std::uint32_t k = list_.row_begin(i); k < list_.row_end(i); ++k)
      if (list_.open(k)) s.open_contacts.push_back({i, list_.neighbor(k), list_.history(k, step_)});
  return s;
}

ThreadTeam* Simulation::team() {
  if (opt_.threads <= 1) {
    team_.reset();
    return nullptr;
  }
  if (!team_ || team_->size() != opt_.threads) {
    team_.reset();  // joins the old workers first
    team_ = std::make_unique<ThreadTeam>(opt_.threads);
  }
  return team_.get();
}

void Simulation::refresh() {
  list_.invalidate();
  compute_forces(false, false);
}

std::int64_t Simulation::sort_every() const {
  if (opt_.sort_interval != 0) return std::max<std::int64_t>(0, opt_.sort_interval);
  return p_.size() >= SimulationOptions::kAutoSortMinParticles ? SimulationOptions::kAutoSortInterval : 0;
}

void Simulation::sort_spatially() {
  const std::vector<std::uint32_t> order = list_.cell_order(p_, box_);
  std::vector<std::uint32_t> new_index(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) new_index[order[k]] = static_cast<std::uint32_t>(k);
  list_.permute(new_index);
  p_.reorder(order);
  ++sorts_;
}

bool Simulation::kick_drift() {
  const double dt = opt_.dt;
  const double hv = 0.5 * dt * units::kInvMass;
  const double hw = 0.5 * dt * units::kInvInertia;
  const std::size_t n = p_.size();
  const bool check = !list_.stale(n);
  const double limit2 = list_.rebuild_limit2(), z0 = list_.build_z0();
  const double lx = box_.lx, ly = box_.ly;
  ThreadTeam* tm = team();
  // With a team, in the pair loop's blocks (see ThreadTeam::run_chunks).
  const int chunks = tm ? PairForces::blocks(tm->size(), n) : 1;
  far_.assign(static_cast<std::size_t>(chunks), 0);
  auto chunk = [&](int c) {
    const std::size_t b = n * static_cast<std::size_t>(c) / static_cast<std::size_t>(chunks);
    const std::size_t e = n * static_cast<std::size_t>(c + 1) / static_cast<std::size_t>(chunks);
    Vec3* x = p_.x.data();
    Vec3* v = p_.v.data();
    Vec3* w = p_.omega.data();
    const Vec3* f = p_.force.data();
    const Vec3* tq = p_.torque.data();
    const std::uint8_t* frozen = p_.frozen.data();
    const BuildPosition* x0 = list_.build_positions();
    double worst = 0.0;
    for (std::size_t i = b; i < e; ++i) {
      if (frozen[i]) continue;
      v[i] += hv * f[i];
      w[i] += hw * tq[i];
      // Wrapped every step (a sphere moves far less than a box length per
      // step), so positions do not depend on when the list was rebuilt.
      x[i] = box_.wrap_once(x[i] + dt * v[i]);
      if (check) {
        const Vec3 at_build{x0[i].x, x0[i].y, x0[i].z + z0};
        worst = std::max(worst, norm2(wrapped_delta(x[i], at_build, lx, ly)));
      }
    }
    far_[static_cast<std::size_t>(c)] = worst > limit2;
  };
  if (tm) {
    tm->run_chunks(chunks, chunk);
  } else {
    chunk(0);
  }
  return std::any_of(far_.begin(), far_.end(), [](std::uint8_t f) { return f != 0; });
}

void Simulation::second_kick(std::size_t begin, std::size_t end) {
  const double hv = 0.5 * opt_.dt * units::kInvMass;
  const double hw = 0.5 * opt_.dt * units::kInvInertia;
  for (std::size_t i = begin; i < end; ++i) {
    if (p_.frozen[i]) continue;
    p_.v[i] += hv * p_.force[i];
    p_.omega[i] += hw * p_.torque[i];
  }
}

void Simulation::compute_forces(bool advance_springs, bool moved_far) {
  const std::size_t n = p_.size();
  auto t0 = Clock::now();
  ThreadTeam* tm = team();
  const std::int64_t every = sort_every();
  const bool sort = advance_springs && every > 0 && step_ % every == 0;
  if (sort || moved_far || opt_.rebuild_every_step || list_.stale(n)) {
    // Stepping keeps the positions in the box (wrap_once); spheres set by
    // hand (refresh()) may be anywhere.
    if (!advance_springs)
      for (std::size_t i = 0; i < n; ++i) p_.x[i] = box_.wrap(p_.x[i]);
    if (sort) sort_spatially();
    list_.build(p_, box_, tm);
  }
  timings_.neighbor += seconds_since(t0);
  t0 = Clock::now();
  const Vec3 weight = units::kMass * opt_.gravity;
  kick_seconds_ = 0.0;
  if (advance_springs) {
    // The second half kick of each block as soon as its forces are final.
    // The calling thread's share is timed as integration.
    main_thread_ = std::this_thread::get_id();
    auto kick = [](void* ctx, std::size_t begin, std::size_t end) {
      auto* sim = static_cast<Simulation*>(ctx);
      const bool main_thread = std::this_thread::get_id() == sim->main_thread_;
      const auto k0 = main_thread ? Clock::now() : Clock::time_point{};
      sim->second_kick(begin, end);
      if (main_thread) sim->kick_seconds_ += seconds_since(k0);
    };
    stats_ = pair_.compute(opt_.dt, step_, box_, p_, list_, tm, weight, true, kick, this);
  } else {
    stats_ = pair_.compute(opt_.dt, step_, box_, p_, list_, tm, weight, false);
  }
  timings_.pair += seconds_since(t0) - kick_seconds_;
  timings_.integrate += kick_seconds_;
}

void Simulation::step() {
  auto t0 = Clock::now();
  const bool moved_far = kick_drift();
  ++step_;
  timings_.integrate += seconds_since(t0);
  compute_forces(true, moved_far);
}

double Simulation::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (p_.frozen[i]) continue;
    e += 0.5 * units::kMass * norm2(p_.v[i]) + 0.5 * units::kInertia * norm2(p_.omega[i]);
  }
  return e;
}

double Simulation::potential_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (!p_.frozen[i]) e -= units::kMass * dot(opt_.gravity, p_.x[i]);
  }
  return e;
}

double Simulation::elastic_energy() const {
  const ContactParams& c = pair_.params();
  const double kt = c.kt();
  double e = 0.0;
  for (std::size_t i = 0; i < list_.rows(); ++i) {
    for (std::uint32_t k = list_.row_begin(i); k < list_.row_end(i); ++k) {
      const std::uint32_t j = list_.neighbor(k);
      const double r = norm(box_.delta(p_.x[i], p_.x[j]));
      if (r >= units::kDiameter) continue;
      const double overlap = units::kDiameter - r;
      // The tangential spring is Hookean in u_t but scaled by f(delta).
      e += with_law(c.model, [&](auto law) {
        return law.normal_energy(c.kn, overlap) +
               0.5 * law.scale(overlap) * kt * norm2(list_.springs()[k]);
      });
    }
  }
  return e;
}

}  // namespace chute
