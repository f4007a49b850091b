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

void Particles::reorder(const std::vector<std::uint32_t>& order) {
  // In place, cycle by cycle: no second copy of the arrays.
  std::vector<bool> done(order.size(), false);
  for (std::size_t s = 0; s < order.size(); ++s) {
    if (done[s] || order[s] == s) continue;
    const Vec3 x0 = x[s], v0 = v[s], w0 = omega[s], f0 = force[s], t0 = torque[s];
    const std::uint8_t fz0 = frozen[s];
    const std::int64_t id0 = id[s];
    std::size_t k = s;
    for (;;) {
      done[k] = true;
      const std::size_t src = order[k];
      if (src == s) break;
      x[k] = x[src];
      v[k] = v[src];
      omega[k] = omega[src];
      force[k] = force[src];
      torque[k] = torque[src];
      frozen[k] = frozen[src];
      id[k] = id[src];
      k = src;
    }
    x[k] = x0;
    v[k] = v0;
    omega[k] = w0;
    force[k] = f0;
    torque[k] = t0;
    frozen[k] = fz0;
    id[k] = id0;
  }
}

}  // namespace chute
