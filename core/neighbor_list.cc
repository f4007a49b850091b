#include "core/neighbor_list.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/thread_team.h"
#include "core/units.h"

namespace chute {

namespace {
// Rows [begin, end) of `rows` rows split evenly over `parts`.
std::size_t block_start(std::size_t rows, int parts, int part) {
  return rows * static_cast<std::size_t>(part) / static_cast<std::size_t>(parts);
}

// Frees a vector's storage (clear() keeps it).
template <class T>
void release(std::vector<T>& v) {
  std::vector<T>().swap(v);
}
}  // namespace

NeighborList::NeighborList(double skin) : skin_(skin), cutoff_(units::kDiameter + skin) {
  if (!(skin > 0.0)) throw std::invalid_argument("NeighborList: skin must be positive");
}

void NeighborList::clear() {
  valid_ = false;
  saved_ready_ = false;
  row_start_.clear();
  neighbor_.clear();
  pair_i_.clear();
  spring_.clear();
  birth_.clear();
  open_.clear();
  saved_.clear();
}

bool NeighborList::needs_rebuild(const Particles& p, const Box& box) const {
  if (stale(p.size())) return true;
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

std::vector<std::uint32_t> NeighborList::cell_order(const Particles& p, const Box& box) {
  bin(p, box);
  // cell_items_ lists the particles cell by cell, by index within a cell.
  return cell_items_;
}

void NeighborList::save_open_contacts() {
  saved_.clear();
  if (!valid_) return;
  for (std::uint32_t i = 0; i < rows(); ++i)
    for (std::uint32_t k = row_start_[i]; k < row_start_[i + 1]; ++k)
      if (open_[k]) saved_.push_back({i, neighbor_[k], history(k)});
}

void NeighborList::permute(const std::vector<std::uint32_t>& new_index) {
  if (!saved_ready_) save_open_contacts();
  for (Saved& s : saved_) {
    const std::uint32_t a = new_index[s.i], b = new_index[s.j];
    // Seen from the other sphere, the spring points the other way.
    if (a > b) s.h.spring = -s.h.spring;
    s.i = std::min(a, b);
    s.j = std::max(a, b);
  }
  std::sort(saved_.begin(), saved_.end(),
            [](const Saved& x, const Saved& y) { return x.i != y.i ? x.i < y.i : x.j < y.j; });
  saved_ready_ = true;
  stale_ = true;
  // Row data no longer describe the particles; build() carries saved_ over.
  valid_ = false;
}

// Rows [begin, end): neighbour indices appended to `out`, row lengths
// written to row_start_[i + 1].
void NeighborList::build_rows(const Particles& p, const Box& box, std::size_t begin,
                              std::size_t end, std::vector<std::uint32_t>& out) {
  const double rc2 = cutoff_ * cutoff_;
  // Distinct neighbour cells along each axis (a periodic axis with fewer
  // than three cells would otherwise visit a cell twice).
  auto axis_cells = [](int c, int count, bool periodic, int cells[3]) {
    int m = 0;
    for (int d = -1; d <= 1; ++d) {
      int k = c + d;
      if (periodic) {
        k = (k + count) % count;
      } else if (k < 0 || k >= count) {
        continue;
      }
      bool seen = false;
      for (int q = 0; q < m; ++q) seen = seen || cells[q] == k;
      if (!seen) cells[m++] = k;
    }
    return m;
  };
  const Vec3* x = p.x.data();
  const std::uint8_t* frozen = p.frozen.data();
  for (std::size_t i = begin; i < end; ++i) {
    const std::uint32_t c = cell_of_[i];
    const int cx = static_cast<int>(c % nx_);
    const int cy = static_cast<int>((c / nx_) % ny_);
    const int cz = static_cast<int>(c / (static_cast<std::uint32_t>(nx_) * ny_));
    int xs[3], ys[3], zs[3];
    const int mx = axis_cells(cx, nx_, true, xs);
    const int my = axis_cells(cy, ny_, true, ys);
    const int mz = axis_cells(cz, nz_, false, zs);
    const std::size_t row_begin = out.size();
    const Vec3 xi = x[i];
    const bool frozen_i = frozen[i] != 0;
    for (int a = 0; a < mz; ++a)
      for (int b = 0; b < my; ++b)
        for (int e = 0; e < mx; ++e) {
          const std::size_t cell = (static_cast<std::size_t>(zs[a]) * ny_ + ys[b]) * nx_ + xs[e];
          for (std::uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
            const std::uint32_t j = cell_items_[k];
            if (j <= i) continue;
            if (frozen_i && frozen[j]) continue;  // base spheres never interact
            if (norm2(wrapped_delta(xi, x[j], box.lx, box.ly)) < rc2) out.push_back(j);
          }
        }
    // Short rows: insertion sort.
    for (std::size_t q = row_begin + 1; q < out.size(); ++q) {
      const std::uint32_t v = out[q];
      std::size_t r = q;
      for (; r > row_begin && out[r - 1] > v; --r) out[r] = out[r - 1];
      out[r] = v;
    }
    row_start_[i + 1] = static_cast<std::uint32_t>(out.size() - row_begin);
  }
}

void NeighborList::fill_pair_rows(const Particles& p, std::size_t begin, std::size_t end) {
  for (std::size_t i = begin; i < end; ++i)
    for (std::uint32_t k = row_start_[i]; k < row_start_[i + 1]; ++k)
      pair_i_[k] = static_cast<std::uint32_t>(i) | ((p.frozen[i] | p.frozen[neighbor_[k]]) ? kBasePair : 0u);
}

// History of rows [begin, end) from saved_: both are sorted by (i, j).
void NeighborList::carry_history(std::size_t begin, std::size_t end) {
  const std::uint32_t first = row_start_[begin], last = row_start_[end];
  std::fill(spring_.begin() + first, spring_.begin() + last, Vec3{});
  std::fill(birth_.begin() + first, birth_.begin() + last, ContactBirth{});
  std::fill(open_.begin() + first, open_.begin() + last, std::uint8_t{0});
  auto s = std::lower_bound(saved_.begin(), saved_.end(), begin,
                            [](const Saved& a, std::size_t row) { return a.i < row; });
  for (; s != saved_.end() && s->i < end; ++s) {
    const std::uint32_t* row = neighbor_.data() + row_start_[s->i];
    const std::uint32_t* row_last = neighbor_.data() + row_start_[s->i + 1];
    const std::uint32_t* it = std::lower_bound(row, row_last, s->j);
    if (it == row_last || *it != s->j) continue;  // no longer listed
    const std::size_t k = static_cast<std::size_t>(it - neighbor_.data());
    spring_[k] = s->h.spring;
    birth_[k] = {s->h.birth_step, s->h.birth_z};
    open_[k] = s->h.birth_step >= 0;
  }
}

void NeighborList::build(const Particles& p, const Box& box, ThreadTeam* team) {
  if (box.lx < 2.0 * cutoff_ || box.ly < 2.0 * cutoff_)
    throw std::invalid_argument("NeighborList: box must be at least twice the cutoff wide");
  const std::size_t n = p.size();
  // The open contacts, kept compactly while the list is rebuilt in place
  // (a contact is about half of the listed pairs).
  if (!saved_ready_) {
    if (valid_ && rows() == n) {
      save_open_contacts();
    } else {
      saved_.clear();
    }
  }
  bin(p, box);
  row_start_.assign(n + 1, 0);
  const int nt = team ? team->size() : 1;
  if (nt == 1) {
    neighbor_.clear();
    build_rows(p, box, 0, n, neighbor_);
    for (std::size_t i = 0; i < n; ++i) row_start_[i + 1] += row_start_[i];
  } else {
    thread_rows_.resize(static_cast<std::size_t>(nt));
    team->run([&](int t) {
      auto& out = thread_rows_[static_cast<std::size_t>(t)];
      out.clear();
      build_rows(p, box, block_start(n, nt, t), block_start(n, nt, t + 1), out);
    });
    for (std::size_t i = 0; i < n; ++i) row_start_[i + 1] += row_start_[i];
    neighbor_.resize(row_start_[n]);
    team->run([&](int t) {
      const auto& out = thread_rows_[static_cast<std::size_t>(t)];
      std::copy(out.begin(), out.end(), neighbor_.begin() + row_start_[block_start(n, nt, t)]);
    });
    for (auto& rows : thread_rows_) release(rows);
  }
  const std::size_t pairs = neighbor_.size();
  spring_.resize(pairs);
  birth_.resize(pairs);
  open_.resize(pairs);
  pair_i_.resize(pairs);
  if (nt == 1) {
    carry_history(0, n);
    fill_pair_rows(p, 0, n);
  } else {
    team->run([&](int t) {
      carry_history(block_start(n, nt, t), block_start(n, nt, t + 1));
      fill_pair_rows(p, block_start(n, nt, t), block_start(n, nt, t + 1));
    });
  }
  release(saved_);
  saved_ready_ = false;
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
  const std::size_t k = static_cast<std::size_t>(it - neighbor_.begin());
  spring_[k] = h.spring;
  birth_[k] = {h.birth_step, h.birth_z};
  open_[k] = h.birth_step >= 0;
  return true;
}

}  // namespace chute
