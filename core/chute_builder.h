// The chute scenario: it only sets initial conditions (a frozen rough base
// and flowing spheres above it); the dynamics are the Simulation's.
#pragma once

#include <cstdint>

#include "core/box.h"
#include "core/particles.h"

namespace chute {

struct ChuteGeometry {
  double base_length = 20.0;  // Lx, d (flow direction, periodic)
  double base_width = 20.0;   // Ly, d (vorticity direction, periodic)
  std::int64_t flowing_particles = 1000;
  std::uint64_t seed = 1;
  // Random sequential addition of base centres (docs/model.md): at least
  // this far apart in the xy plane, heights uniform in [0, base_height_range].
  double base_min_separation = 0.8;  // d
  double base_height_range = 0.5;    // d

  // Throws ValidationError naming the job-spec field.
  void validate() const;
};

struct ChuteState {
  Box box;
  Particles particles;  // base spheres first (frozen), then flowing ones
};

// A random monolayer of frozen spheres over [0, lx) x [0, ly), saturated:
// random sequential addition until no further centre fits (checked on a
// fine grid), so the largest hole is bounded and no sphere falls through.
Particles build_random_base(const Box& box, double min_separation, double height_range,
                            std::uint64_t seed);

// Base plus `flowing_particles` spheres on a jittered lattice above it,
// without overlap, with small random velocities. Deterministic from seed.
ChuteState build_chute(const ChuteGeometry& geometry);

// g (sin theta, 0, -cos theta) in units of g.
Vec3 chute_gravity(double angle_deg);

}  // namespace chute
