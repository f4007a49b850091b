#include "core/simulation.h"

#include <chrono>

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
  list_.build(p_, box_);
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
      if (list_.history(k).birth_step >= 0) s.open_contacts.push_back({i, list_.neighbor(k), list_.history(k)});
  return s;
}

void Simulation::refresh() {
  list_.invalidate();
  compute_forces(false);
}

void Simulation::compute_forces(bool advance_springs) {
  const std::size_t n = p_.size();
  auto t0 = Clock::now();
  if (opt_.rebuild_every_step || list_.needs_rebuild(p_, box_)) {
    for (std::size_t i = 0; i < n; ++i) p_.x[i] = box_.wrap(p_.x[i]);
    list_.build(p_, box_);
  }
  timings_.neighbor += seconds_since(t0);
  t0 = Clock::now();
  const Vec3 weight = units::kMass * opt_.gravity;
  for (std::size_t i = 0; i < n; ++i) {
    p_.force[i] = p_.frozen[i] ? Vec3{} : weight;
    p_.torque[i] = Vec3{};
  }
  stats_ = pair_.compute(opt_.dt, step_, box_, p_, list_, opt_.threads, advance_springs);
  timings_.pair += seconds_since(t0);
}

void Simulation::step() {
  const double dt = opt_.dt;
  const double hv = 0.5 * dt * units::kInvMass;
  const double hw = 0.5 * dt * units::kInvInertia;
  const std::size_t n = p_.size();
  auto t0 = Clock::now();
  for (std::size_t i = 0; i < n; ++i) {
    if (p_.frozen[i]) continue;
    p_.v[i] += hv * p_.force[i];
    p_.omega[i] += hw * p_.torque[i];
    // Wrapped every step (a sphere moves far less than a box length per
    // step), so positions do not depend on when the list was rebuilt.
    p_.x[i] = box_.wrap_once(p_.x[i] + dt * p_.v[i]);
  }
  ++step_;
  timings_.integrate += seconds_since(t0);
  compute_forces(true);
  t0 = Clock::now();
  for (std::size_t i = 0; i < n; ++i) {
    if (p_.frozen[i]) continue;
    p_.v[i] += hv * p_.force[i];
    p_.omega[i] += hw * p_.torque[i];
  }
  timings_.integrate += seconds_since(t0);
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
      const double en = c.model == ContactModel::kHertz ? HertzLaw::normal_energy(c.kn, overlap)
                                                        : HookeLaw::normal_energy(c.kn, overlap);
      // The tangential spring is Hookean in u_t but scaled by f(delta).
      const double f = c.model == ContactModel::kHertz ? HertzLaw::scale(overlap) : 1.0;
      e += en + 0.5 * f * kt * norm2(list_.history(k).spring);
    }
  }
  return e;
}

}  // namespace chute
