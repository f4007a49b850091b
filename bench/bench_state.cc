#include "bench/bench_state.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/neighbor_list.h"
#include "core/units.h"

namespace chute::bench {

BenchState replicate(const Box& box, const Particles& p, int k, int l) {
  if (k < 1 || l < 1) throw std::invalid_argument("replicate: counts must be >= 1");
  BenchState out;
  out.box = Box{box.lx * k, box.ly * l};
  const std::int64_t stride =
      p.size() == 0 ? 0 : *std::max_element(p.id.begin(), p.id.end()) + 1;
  for (int b = 0; b < l; ++b)
    for (int a = 0; a < k; ++a) {
      const Vec3 shift{a * box.lx, b * box.ly, 0.0};
      const std::int64_t offset = (static_cast<std::int64_t>(b) * k + a) * stride;
      for (std::size_t i = 0; i < p.size(); ++i) {
        out.particles.add(p.x[i] + shift, p.v[i], p.frozen[i] != 0,
                          p.id[i] + offset);
        out.particles.omega.back() = p.omega[i];
      }
    }
  return out;
}

BenchState crop(const Box& box, const Particles& p, double side, double max_overlap) {
  if (!(side >= 2.2) || side > box.lx || side > box.ly)
    throw std::invalid_argument("crop: side " + std::to_string(side) + " is outside [2.2, " +
                                std::to_string(std::min(box.lx, box.ly)) + "]");
  BenchState kept;
  kept.box = Box{side, side};
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.x[i].x >= side || p.x[i].y >= side) continue;
    kept.particles.add(p.x[i], p.v[i], p.frozen[i] != 0, p.id[i]);
    kept.particles.omega.back() = p.omega[i];
  }
  // Pairs across the new seam (the minimum image is not the direct
  // difference) that overlap by more than max_overlap.
  NeighborList list(0.1);
  list.build(kept.particles, kept.box);
  const Particles& q = kept.particles;
  std::vector<char> drop(q.size(), 0);
  const double limit = units::kDiameter - max_overlap;
  for (std::size_t i = 0; i < list.rows(); ++i)
    for (std::uint32_t m = list.row_begin(i); m < list.row_end(i); ++m) {
      const std::uint32_t j = list.neighbor(m);
      if (drop[i] || drop[j]) continue;
      const Vec3 image = kept.box.delta(q.x[i], q.x[j]);
      if (image == q.x[i] - q.x[j]) continue;  // not across the seam
      if (norm(image) >= limit) continue;
      drop[q.frozen[i] ? j : i] = 1;  // never a base sphere (not both frozen: unlisted)
    }
  BenchState out;
  out.box = kept.box;
  for (std::size_t i = 0; i < q.size(); ++i) {
    if (drop[i]) {
      ++out.removed;
      continue;
    }
    out.particles.add(q.x[i], q.v[i], q.frozen[i] != 0, q.id[i]);
    out.particles.omega.back() = q.omega[i];
  }
  return out;
}

}  // namespace chute::bench
