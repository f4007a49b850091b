#include "core/profiles.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/units.h"

namespace chute {

double sphere_slab_volume(double zc, double r, double z_lo, double z_hi) {
  const double a = std::max(z_lo - zc, -r);
  const double b = std::min(z_hi - zc, r);
  if (b <= a) return 0.0;
  // Integral of pi (r^2 - u^2) du over [a, b].
  auto primitive = [r](double u) { return r * r * u - u * u * u / 3.0; };
  return std::numbers::pi * (primitive(b) - primitive(a));
}

ProfileAccumulator::ProfileAccumulator(const Box& box, double slab_thickness, double z_origin)
    : box_(box), dz_(slab_thickness), z0_(z_origin) {}

void ProfileAccumulator::grow(std::size_t slabs) {
  if (slabs <= volume_.size()) return;
  volume_.resize(slabs, 0.0);
  vx_sum_.resize(slabs, 0.0);
  count_.resize(slabs, 0.0);
}

void ProfileAccumulator::sample(const Particles& p) {
  constexpr double r = units::kRadius;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.frozen[i]) continue;
    const double z = p.x[i].z;
    if (z + r <= z0_) continue;
    const auto first = static_cast<std::size_t>(std::max(0.0, std::floor((z - r - z0_) / dz_)));
    const auto last = static_cast<std::size_t>(std::floor((z + r - z0_) / dz_));
    grow(last + 1);
    for (std::size_t k = first; k <= last; ++k) {
      const double lo = z0_ + static_cast<double>(k) * dz_;
      volume_[k] += sphere_slab_volume(z, r, lo, lo + dz_);
    }
    if (z >= z0_) {
      const auto k = static_cast<std::size_t>(std::floor((z - z0_) / dz_));
      vx_sum_[k] += p.v[i].x;
      count_[k] += 1.0;
    }
  }
  ++samples_;
}

DepthProfiles ProfileAccumulator::result() const {
  DepthProfiles out;
  out.slab_thickness = dz_;
  out.samples = samples_;
  const double slab_volume = box_.lx * box_.ly * dz_;
  const double norm = samples_ > 0 ? 1.0 / (static_cast<double>(samples_) * slab_volume) : 0.0;
  for (std::size_t k = 0; k < volume_.size(); ++k) {
    out.z.push_back(z0_ + (static_cast<double>(k) + 0.5) * dz_);
    out.phi.push_back(volume_[k] * norm);
    out.vx.push_back(count_[k] > 0.0 ? vx_sum_[k] / count_[k] : 0.0);
  }
  return out;
}

}  // namespace chute
