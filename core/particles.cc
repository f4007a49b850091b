#include "core/particles.h"

#include <algorithm>

namespace chute {

std::size_t Particles::flowing_count() const {
  return static_cast<std::size_t>(std::count(frozen.begin(), frozen.end(), std::uint8_t{0}));
}

void Particles::add(const Vec3& position, const Vec3& velocity, bool is_frozen,
                    std::int64_t sphere_id) {
  x.push_back(position);
  v.push_back(is_frozen ? Vec3{} : velocity);
  omega.emplace_back();
  force.emplace_back();
  torque.emplace_back();
  frozen.push_back(is_frozen ? 1 : 0);
  id.push_back(sphere_id >= 0 ? sphere_id : static_cast<std::int64_t>(x.size() - 1));
}

}  // namespace chute
