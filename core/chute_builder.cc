#include "core/chute_builder.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/rng.h"
#include "core/units.h"
#include "core/validation_error.h"

namespace chute {

void ChuteGeometry::validate() const {
  // The neighbour search needs a periodic box at least twice the cutoff.
  require_in_range("geometry.base_length_d", base_length, 3.0, false, 1e4, false);
  require_in_range("geometry.base_width_d", base_width, 3.0, false, 1e4, false);
  if (flowing_particles < 1 || flowing_particles > 100'000'000)
    throw ValidationError("geometry.flowing_particles", std::to_string(flowing_particles),
                          "[1, 100000000]");
  require_in_range("geometry.base_min_separation_d", base_min_separation, 0.5, false, 1.0, false);
  require_in_range("geometry.base_height_range_d", base_height_range, 0.0, false, 1.0, false);
}

namespace {

// Centres of the base in the xy plane, hashed into square cells of the
// exclusion distance so a test looks at nine cells.
class DiskGrid {
 public:
  DiskGrid(const Box& box, double separation)
      : box_(box),
        sep2_(separation * separation),
        nx_(std::max(1, static_cast<int>(box.lx / separation))),
        ny_(std::max(1, static_cast<int>(box.ly / separation))),
        cells_(static_cast<std::size_t>(nx_) * ny_) {}

  bool fits(double x, double y) const {
    const int cx = cell_x(x), cy = cell_y(y);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const auto& cell = cells_[index((cx + dx + nx_) % nx_, (cy + dy + ny_) % ny_)];
        for (const auto& c : cell) {
          const Vec3 d = box_.delta({x, y, 0.0}, {c.x, c.y, 0.0});
          if (d.x * d.x + d.y * d.y < sep2_) return false;
        }
      }
    return true;
  }
  void add(double x, double y) {
    cells_[index(cell_x(x), cell_y(y))].push_back({x, y, 0.0});
    points_.push_back({x, y, 0.0});
  }
  const std::vector<Vec3>& points() const { return points_; }

 private:
  int cell_x(double x) const { return std::min(nx_ - 1, static_cast<int>(x / box_.lx * nx_)); }
  int cell_y(double y) const { return std::min(ny_ - 1, static_cast<int>(y / box_.ly * ny_)); }
  std::size_t index(int cx, int cy) const { return static_cast<std::size_t>(cy) * nx_ + cx; }

  Box box_;
  double sep2_;
  int nx_, ny_;
  std::vector<std::vector<Vec3>> cells_;
  std::vector<Vec3> points_;
};

}  // namespace

Particles build_random_base(const Box& box, double min_separation, double height_range,
                            std::uint64_t seed) {
  Rng rng(seed);
  DiskGrid grid(box, min_separation);
  // Random sequential addition until insertions become rare...
  constexpr int kMaxConsecutiveFailures = 5000;
  for (int failures = 0; failures < kMaxConsecutiveFailures;) {
    const double x = rng.uniform(0.0, box.lx), y = rng.uniform(0.0, box.ly);
    if (grid.fits(x, y)) {
      grid.add(x, y);
      failures = 0;
    } else {
      ++failures;
    }
  }
  // ...then saturate: offer every point of a fine grid, in random order, so
  // that no hole large enough for another centre remains.
  constexpr double kProbeSpacing = 0.02;  // d
  const int px = static_cast<int>(std::ceil(box.lx / kProbeSpacing));
  const int py = static_cast<int>(std::ceil(box.ly / kProbeSpacing));
  std::vector<std::uint32_t> order(static_cast<std::size_t>(px) * py);
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = static_cast<std::uint32_t>(k);
  for (std::size_t k = order.size(); k > 1; --k) {
    const std::size_t r = static_cast<std::size_t>(rng.next() % k);
    std::swap(order[k - 1], order[r]);
  }
  for (const std::uint32_t k : order) {
    const double x = (static_cast<double>(k % static_cast<std::uint32_t>(px)) + 0.5) * box.lx / px;
    const double y = (static_cast<double>(k / static_cast<std::uint32_t>(px)) + 0.5) * box.ly / py;
    if (grid.fits(x, y)) grid.add(x, y);
  }

  Particles base;
  for (const Vec3& c : grid.points()) base.add({c.x, c.y, rng.uniform(0.0, height_range)}, {}, true);
  return base;
}

ChuteState build_chute(const ChuteGeometry& g) {
  g.validate();
  ChuteState s;
  s.box.lx = g.base_length;
  s.box.ly = g.base_width;
  s.particles = build_random_base(s.box, g.base_min_separation, g.base_height_range, g.seed);

  // Flowing spheres on a simple lattice with a spacing above d, jittered so
  // the pile does not start in a crystal; the jitter keeps every pair apart.
  constexpr double kSpacing = 1.1;
  constexpr double kJitter = 0.03;
  constexpr double kInitialSpeed = 0.1;
  Rng rng(g.seed ^ 0x5eed'c4a7'e000'0001ULL);
  const int nx = std::max(1, static_cast<int>(std::floor(g.base_length / kSpacing)));
  const int ny = std::max(1, static_cast<int>(std::floor(g.base_width / kSpacing)));
  const double ax = g.base_length / nx, ay = g.base_width / ny;  // >= kSpacing
  const double z0 = g.base_height_range + units::kDiameter + 0.1;
  for (std::int64_t k = 0; k < g.flowing_particles; ++k) {
    const std::int64_t layer = k / (nx * ny);
    const std::int64_t in_layer = k % (nx * ny);
    const Vec3 site{(static_cast<double>(in_layer % nx) + 0.5) * ax,
                    (static_cast<double>(in_layer / nx) + 0.5) * ay,
                    z0 + static_cast<double>(layer) * kSpacing};
    const Vec3 jitter{rng.uniform(-kJitter, kJitter), rng.uniform(-kJitter, kJitter),
                      rng.uniform(-kJitter, kJitter)};
    const Vec3 velocity{rng.uniform(-kInitialSpeed, kInitialSpeed),
                        rng.uniform(-kInitialSpeed, kInitialSpeed),
                        rng.uniform(-kInitialSpeed, kInitialSpeed)};
    s.particles.add(s.box.wrap(site + jitter), velocity, false);
  }
  return s;
}

Vec3 chute_gravity(double angle_deg) {
  const double theta = angle_deg * std::numbers::pi / 180.0;
  return {std::sin(theta), 0.0, -std::cos(theta)};
}

}  // namespace chute
