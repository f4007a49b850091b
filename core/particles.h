// Particle state as structure-of-arrays. Frozen (base) spheres live in the
// same arrays as flowing ones so that one neighbour list covers both; the
// integrator skips them and the pair loop never pairs two of them. The
// simulation may reorder the spheres (spatial sorting); `id` follows them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/vec3.h"

namespace chute {

struct Particles {
  std::vector<Vec3> x;      // position, d
  std::vector<Vec3> v;      // velocity, sqrt(g d)
  std::vector<Vec3> omega;  // angular velocity, 1/tau
  std::vector<Vec3> force;  // mg
  std::vector<Vec3> torque; // mg d
  std::vector<std::uint8_t> frozen;  // 1 for base spheres
  std::vector<std::int64_t> id;      // stable identity, survives reordering

  std::size_t size() const { return x.size(); }
  std::size_t flowing_count() const;

  // Appends a sphere at rest (forces zero); the id is its index unless given.
  void add(const Vec3& position, const Vec3& velocity, bool is_frozen, std::int64_t sphere_id = -1);

  // Reorders every array: the sphere at order[k] moves to index k (order
  // is a permutation of the indices).
  void reorder(const std::vector<std::uint32_t>& order);
};

}  // namespace chute
