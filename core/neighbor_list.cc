#include "core/neighbor_list.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/units.h"

namespace chute {

NeighborList::NeighborList(double skin) : skin_(skin), cutoff_(units::kDiameter + skin) {
  if (!(skin > 0.0)) throw std::invalid_argument("NeighborList: skin must be positive");
}

bool NeighborList::needs_rebuild(const Particles& p, const Box& box) const {
  if (!valid_ || stale_ || x_at_build_.size() != p.size()) return true;
  const double limit2 = 0.25 * skin_ * skin_;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.frozen[i]) continue;
    if (norm2(box.delta(p.x[i], x_at_build_[i])) > limit2) return true;
  }
  return false;
}

void NeighborList::bin(const Particles& p, const Box& box) {
  const std::size_t n = p.size();
  // Periodic directions: an integer number of cells no smaller than the cutoff.
  nx_ = std::max(1, static_cast<int>(std::floor(box.lx / cutoff_)));
  ny_ = std::max(1, static_cast<int>(std::floor(box.ly / cutoff_)));
  cell_x_ = box.lx / nx_;
  cell_y_ = box.ly / ny_;
  // Open z: span the particles, but cap the number of layers so that a
  // sphere flung far above the pile cannot blow up the grid. Clamping the
  // top layer keeps the search exact: two spheres within the cutoff still
  // land in the same or adjacent layers.
  double zmin = 0.0, zmax = 0.0;
  if (n > 0) {
    auto [lo, hi] = std::minmax_element(p.x.begin(), p.x.end(),
                                        [](const Vec3& a, const Vec3& b) { return a.z < b.z; });
    zmin = lo->z;
    zmax = hi->z;
  }
  zmin_ = zmin;
  cell_z_ = cutoff_;
  const std::size_t max_cells = std::max<std::size_t>(4 * n, 64);
  const std::size_t layers_cap = std::max<std::size_t>(1, max_cells / (nx_ * ny_));
  const double span_layers = std::floor((zmax - zmin) / cell_z_) + 1.0;
  nz_ = static_cast<int>(std::min<double>(span_layers, static_cast<double>(layers_cap)));

  const std::size_t ncells = static_cast<std::size_t>(nx_) * ny_ * nz_;
  cell_start_.assign(ncells + 1, 0);
  cell_of_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& x = p.x[i];
    const int cx = std::min(nx_ - 1, static_cast<int>(x.x / cell_x_));
    const int cy = std::min(ny_ - 1, static_cast<int>(x.y / cell_y_));
    const int cz = std::min(nz_ - 1, static_cast<int>((x.z - zmin_) / cell_z_));
    const std::uint32_t c = static_cast<std::uint32_t>((cz * ny_ + cy) * nx_ + cx);
    cell_of_[i] = c;
    ++cell_start_[c + 1];
  }
  for (std::size_t c = 0; c < ncells; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_items_.resize(n);
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) cell_items_[fill[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
}

void NeighborList::build(const Particles& p, const Box& box) {
  if (box.lx < 2.0 * cutoff_ || box.ly < 2.0 * cutoff_)
    throw std::invalid_argument("NeighborList: box must be at least twice the cutoff wide");
  const std::size_t n = p.size();
  // Positions must be inside the box for binning; the caller wraps them.
  bin(p, box);

  std::vector<std::uint32_t> new_start(n + 1, 0);
  std::vector<std::uint32_t> new_neighbor;
  new_neighbor.reserve(neighbor_.size() + n);
  const double rc2 = cutoff_ * cutoff_;

  // Distinct neighbour cells along each axis (a periodic axis with fewer
  // than three cells would otherwise visit a cell twice).
  auto axis_cells = [](int c, int count, bool periodic, int out[3]) {
    int m = 0;
    for (int d = -1; d <= 1; ++d) {
      int k = c + d;
      if (periodic) {
        k = (k + count) % count;
      } else if (k < 0 || k >= count) {
        continue;
      }
      bool seen = false;
      for (int q = 0; q < m; ++q) seen = seen || out[q] == k;
      if (!seen) out[m++] = k;
    }
    return m;
  };

  for (std::size_t i = 0; i < n; ++i) {
    new_start[i] = static_cast<std::uint32_t>(new_neighbor.size());
    const std::uint32_t c = cell_of_[i];
    const int cx = static_cast<int>(c % nx_);
    const int cy = static_cast<int>((c / nx_) % ny_);
    const int cz = static_cast<int>(c / (static_cast<std::uint32_t>(nx_) * ny_));
    int xs[3], ys[3], zs[3];
    const int mx = axis_cells(cx, nx_, true, xs);
    const int my = axis_cells(cy, ny_, true, ys);
    const int mz = axis_cells(cz, nz_, false, zs);
    const std::size_t row_begin = new_neighbor.size();
    for (int a = 0; a < mz; ++a)
      for (int b = 0; b < my; ++b)
        for (int e = 0; e < mx; ++e) {
          const std::size_t cell = (static_cast<std::size_t>(zs[a]) * ny_ + ys[b]) * nx_ + xs[e];
          for (std::uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
            const std::uint32_t j = cell_items_[k];
            if (j <= i) continue;
            if (p.frozen[i] && p.frozen[j]) continue;  // base spheres never interact
            if (norm2(box.delta(p.x[i], p.x[j])) < rc2) new_neighbor.push_back(j);
          }
        }
    std::sort(new_neighbor.begin() + static_cast<std::ptrdiff_t>(row_begin), new_neighbor.end());
  }
  new_start[n] = static_cast<std::uint32_t>(new_neighbor.size());

  // Carry history over: both rows are sorted by j, so a merge finds the
  // pairs present in both lists.
  std::vector<ContactHistory> new_history(new_neighbor.size());
  if (valid_ && rows() == n) {
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t a = row_start_[i], a_end = row_start_[i + 1];
      std::uint32_t b = new_start[i], b_end = new_start[i + 1];
      while (a < a_end && b < b_end) {
        if (neighbor_[a] < new_neighbor[b]) {
          ++a;
        } else if (new_neighbor[b] < neighbor_[a]) {
          ++b;
        } else {
          new_history[b++] = history_[a++];
        }
      }
    }
  }

  row_start_ = std::move(new_start);
  neighbor_ = std::move(new_neighbor);
  history_ = std::move(new_history);
  x_at_build_ = p.x;
  valid_ = true;
  stale_ = false;
  ++builds_;
}

bool NeighborList::set_history(std::uint32_t i, std::uint32_t j, const ContactHistory& h) {
  if (i >= rows()) return false;
  const auto first = neighbor_.begin() + row_start_[i];
  const auto last = neighbor_.begin() + row_start_[i + 1];
  const auto it = std::lower_bound(first, last, j);
  if (it == last || *it != j) return false;
  history_[static_cast<std::size_t>(it - neighbor_.begin())] = h;
  return true;
}

}  // namespace chute
