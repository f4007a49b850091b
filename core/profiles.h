// Depth profiles accumulated online over slabs of the pile: the volume
// fraction by the exact sphere-slab intersection volume (so a slab thinner
// than d is still right), and the mean flow velocity of spheres whose centre
// lies in the slab.
#pragma once

#include <cstdint>
#include <vector>

#include "core/box.h"
#include "core/chute_run.h"
#include "core/particles.h"

namespace chute {

// Volume of a sphere of radius r centred at height zc between z_lo and z_hi.
double sphere_slab_volume(double zc, double r, double z_lo, double z_hi);

class ProfileAccumulator {
 public:
  // Slabs [z_origin + k dz, z_origin + (k+1) dz), k >= 0; they grow upward as
  // needed. Spheres below z_origin are ignored.
  ProfileAccumulator(const Box& box, double slab_thickness, double z_origin = -1.0);

  void sample(const Particles& p);
  DepthProfiles result() const;

 private:
  void grow(std::size_t slabs);

  Box box_;
  double dz_, z0_;
  std::int64_t samples_ = 0;
  std::vector<double> volume_;  // summed over samples
  std::vector<double> vx_sum_;
  std::vector<double> count_;
};

}  // namespace chute
