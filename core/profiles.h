// Depth profiles accumulated online over slabs of the pile: the volume
// fraction by the exact sphere-slab intersection volume (so a slab thinner
// than d is still right), velocity moments of the spheres centred in the
// slab, coordination, and the kinetic + contact stress.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/box.h"
#include "core/pair_forces.h"
#include "core/particles.h"
#include "core/run_results.h"

namespace chute {

// Volume of a sphere of radius r centred at height zc between z_lo and z_hi.
double sphere_slab_volume(double zc, double r, double z_lo, double z_hi);

class ProfileAccumulator {
 public:
  // Slabs [z_origin + k dz, z_origin + (k+1) dz), k >= 0; they grow upward as
  // needed. Spheres below z_origin are ignored.
  ProfileAccumulator(const Box& box, double slab_thickness, double z_origin = -1.0);

  // One sample of the state; `contacts` are the touching pairs with their
  // forces (Simulation::contact_forces).
  void sample(const Particles& p, const std::vector<PairForces::ContactForce>& contacts);
  // The same sample in parts, for contacts streamed from the pair loop
  // rather than stored (Simulation::for_each_contact_force): the
  // particles, then each contact in list order, then end_sample().
  void sample_particles(const Particles& p) { sample_particles(p, 0, p.size()); }
  void add_contact(const Particles& p, const PairForces::ContactForce& c);
  void end_sample() { ++samples_; }
  // A sample taken in parts, on several threads (ChuteObservers): each
  // part accumulates particles [begin, end) and their rows' contacts into
  // a partial accumulator of the same slabs; the parts are then added,
  // slab by slab and always in part order (add_slabs over disjoint slab
  // ranges may run at once), so the sums do not depend on which thread
  // took which part.
  void sample_particles(const Particles& p, std::size_t begin, std::size_t end);
  // Empties the sums for the next part (a partial accumulator's slabs then
  // start where its first sphere or contact is).
  void clear_sums();
  // One past the highest slab held.
  std::size_t slab_end() const { return first_ + sums_.volume.size(); }
  void reserve_slabs(std::size_t slabs) { grow(first_, slabs); }
  // Adds part's sums of slabs [k_begin, k_end) (within both accumulators' slabs).
  void add_slabs(const ProfileAccumulator& part, std::size_t k_begin, std::size_t k_end);
  // Averages so far: z, phi, vx, granular_temperature, n_c, stress_measured
  // and the derived shear rate and weight stresses (see finish_profiles).
  DepthProfiles result(double angle_deg, double t_col) const;

  double slab_thickness() const { return dz_; }
  double z_origin() const { return z0_; }
  std::int64_t samples() const { return samples_; }

  // Accumulator state, for checkpoints.
  struct Sums {
    std::vector<double> volume, count, contacts;
    std::vector<std::array<double, 3>> v, vv;
    std::vector<std::array<double, 9>> virial;  // kinetic (m v v) + contact (r F)
  };
  const Sums& sums() const { return sums_; }
  void restore(const Sums& sums, std::int64_t samples) {
    sums_ = sums;
    samples_ = samples;
    first_ = 0;
    partial_ = false;
  }

 private:
  std::size_t slab_of(double z) const;
  // Makes room for slabs [lo, hi).
  void grow(std::size_t lo, std::size_t hi);
  void add_contact_virial(double z_i, double z_j, const Vec3& r_ij, const Vec3& f_i);

  Box box_;
  double dz_, z0_;
  std::int64_t samples_ = 0;
  // sums_ holds slabs [first_, first_ + size): 0 but in a partial
  // accumulator (clear_sums()), which keeps only the slabs its part touches.
  std::size_t first_ = 0;
  bool partial_ = false;
  Sums sums_;
};

// Shear rate and (1/shear rate)/t_col by central differences of vx, and
// the stresses from the weight of the material above each slab centre.
void finish_profiles(DepthProfiles& prof, double angle_deg, double t_col);

// Pile height: where phi, coming down from the top, first reaches half its
// bulk value (the mean over the middle of the pile). 0 for an empty profile.
double pile_height(const DepthProfiles& prof);

}  // namespace chute
