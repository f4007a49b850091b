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

namespace {
// One array at a time, so that the extra memory is one array's worth.
template <class T>
void gather(std::vector<T>& a, const std::vector<std::uint32_t>& order) {
  std::vector<T> out(a.size());
  for (std::size_t k = 0; k < order.size(); ++k) out[k] = a[order[k]];
  a.swap(out);
}
}  // namespace

void Particles::reorder(const std::vector<std::uint32_t>& order) {
  gather(x, order);
  gather(v, order);
  gather(omega, order);
  gather(force, order);
  gather(torque, order);
  gather(frozen, order);
  gather(id, order);
}

}  // namespace chute
