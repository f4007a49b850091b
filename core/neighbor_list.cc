#include "core/neighbor_list.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/thread_team.h"
#include "core/units.h"

namespace chute {

namespace {
// Rows [begin, end) of `rows` rows split evenly over `parts`.
std::size_t block_start(std::size_t rows, int parts, int part) {
  return rows * static_cast<std::size_t>(part) / static_cast<std::size_t>(parts);
}

}  // namespace

// Resizes within the capacity where it can; otherwise reserves a quarter
// more, so that a list that grows a little does not reallocate at every
// build (unused capacity is never touched, so it costs no memory).
template <class T>
void NeighborList::grow(std::vector<T>& v, std::size_t size) {
  if (size > v.capacity()) v.reserve(size + size / 4);
  v.resize(size);
}

NeighborList::NeighborList(double skin) : skin_(skin), cutoff_(units::kDiameter + skin) {
  if (!(skin > 0.0)) throw std::invalid_argument("NeighborList: skin must be positive");
}

void NeighborList::clear() {
  valid_ = false;
  compact_ = false;
  row_start_.clear();
  neighbor_.clear();
  spring_.clear();
  birth_.clear();
  open_.clear();
}

bool NeighborList::needs_rebuild(const Particles& p, const Box& box) const {
  if (stale(p.size())) return true;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.frozen[i]) continue;
    const BuildPosition& b = x_at_build_[i];
    const Vec3 x0{b.x, b.y, b.z + build_z0_};
    if (norm2(box.delta(p.x[i], x0)) > rebuild_limit2_) return true;
  }
  return false;
}

void NeighborList::bin(const Particles& p, const Box& box) {
  const std::size_t n = p.size();
  // A blown-up simulation (a step unstable for its contact parameters)
  // flings spheres more than a box length in one step, or to non-finite
  // positions; casting those to cell indices would write out of bounds,
  // so the run ends here with an error instead. (NaN fails every test.)
  constexpr double kFarZ = 1e9;  // d; no pile is this high
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& x = p.x[i];
    if (!(x.x >= 0.0 && x.x <= box.lx && x.y >= 0.0 && x.y <= box.ly && std::abs(x.z) < kFarZ))
      throw std::runtime_error("sphere " + std::to_string(i) + " is at (" + std::to_string(x.x) + ", " +
                               std::to_string(x.y) + ", " + std::to_string(x.z) +
                               ") d, outside the box: the simulation blew up (the step is unstable for "
                               "these contact parameters and run.dt_tau)");
  }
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
  zmax_ = zmax;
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

std::uint32_t NeighborList::compact_open_contacts() {
  std::uint32_t q = 0;
  std::uint32_t k_begin = row_start_[0];
  for (std::size_t i = 0; i < rows(); ++i) {
    const std::uint32_t k_end = row_start_[i + 1];
    row_start_[i] = q;
    for (std::uint32_t k = k_begin; k < k_end; ++k) {
      if (!open_[k]) continue;
      neighbor_[q] = neighbor_[k];
      spring_[q] = spring_[k];
      birth_[q] = birth_[k];
      ++q;
    }
    k_begin = k_end;
  }
  row_start_[rows()] = q;
  return q;
}

void NeighborList::permute(const std::vector<std::uint32_t>& new_index) {
  if (!compact_) {
    const bool keep = valid_ && rows() == new_index.size();
    const std::uint32_t contacts = keep ? compact_open_contacts() : 0;
    if (!keep) row_start_.assign(new_index.size() + 1, 0);
    neighbor_.resize(contacts);
    spring_.resize(contacts);
    birth_.resize(contacts);
    compact_ = true;
  }
  const std::size_t n = new_index.size(), contacts = neighbor_.size();
  // Each contact under its new indices (a, b), a < b; seen from the other
  // sphere the spring points the other way. The scratch is the first
  // chunk's row buffer when it is large enough (one thread: it holds a
  // whole list), idle between builds, so that sorting allocates no more.
  std::vector<std::uint32_t> own;
  if (chunk_rows_.empty()) chunk_rows_.resize(1);
  std::vector<std::uint32_t>& dest = chunk_rows_.front().capacity() >= contacts ? chunk_rows_.front() : own;
  dest.resize(contacts);
  new_start_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t q = row_start_[i]; q < row_start_[i + 1]; ++q) {
      std::uint32_t a = new_index[i], b = new_index[neighbor_[q]];
      if (a > b) {
        std::swap(a, b);
        spring_[q] = -spring_[q];
      }
      neighbor_[q] = b;
      dest[q] = a;  // the new row, for now
      ++new_start_[a + 1];
    }
  for (std::size_t a = 0; a < n; ++a) new_start_[a + 1] += new_start_[a];
  // Counting sort by new row: dest[q] becomes the contact's new place...
  {
    std::vector<std::uint32_t> fill(new_start_.begin(), new_start_.end() - 1);
    for (std::size_t q = 0; q < contacts; ++q) dest[q] = fill[dest[q]]++;
  }
  // ... and the permutation is applied in place, cycle by cycle.
  for (std::uint32_t q = 0; q < contacts; ++q)
    while (dest[q] != q) {
      const std::uint32_t r = dest[q];
      std::swap(neighbor_[q], neighbor_[r]);
      std::swap(spring_[q], spring_[r]);
      std::swap(birth_[q], birth_[r]);
      std::swap(dest[q], dest[r]);
    }
  row_start_.swap(new_start_);
  // Rows sorted by partner (insertion sort: a row holds a few contacts).
  for (std::size_t a = 0; a < n; ++a)
    for (std::uint32_t q = row_start_[a] + 1; q < row_start_[a + 1]; ++q)
      for (std::uint32_t r = q; r > row_start_[a] && neighbor_[r - 1] > neighbor_[r]; --r) {
        std::swap(neighbor_[r - 1], neighbor_[r]);
        std::swap(spring_[r - 1], spring_[r]);
        std::swap(birth_[r - 1], birth_[r]);
      }
  stale_ = true;
  // Row data no longer describe the particles; build() spreads the contacts.
  valid_ = false;
}

// Rows [begin, end): neighbour indices appended to `out`, row lengths
// written to new_start_[i + 1].
void NeighborList::build_rows(const Particles& p, const Box& box, std::size_t begin,
                              std::size_t end, std::vector<std::uint32_t>& out) {
  const double rc2 = cutoff_ * cutoff_;
  const double lx = box.lx, ly = box.ly;
  // Distinct neighbour cells along y and z (a periodic axis with fewer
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
  // Along x the three cells cx-1..cx+1 are adjacent in cell_items_ unless
  // the row wraps: one or two ranges of cells [lo, hi].
  auto x_ranges = [this](int cx, int lo[2], int hi[2]) {
    if (nx_ < 3) {
      lo[0] = 0;
      hi[0] = nx_ - 1;
      return 1;
    }
    if (cx == 0) {
      lo[0] = 0, hi[0] = 1, lo[1] = hi[1] = nx_ - 1;
      return 2;
    }
    if (cx == nx_ - 1) {
      lo[0] = 0, hi[0] = 0, lo[1] = nx_ - 2, hi[1] = nx_ - 1;
      return 2;
    }
    lo[0] = cx - 1, hi[0] = cx + 1;
    return 1;
  };
  const Vec3* x = p.x.data();
  const std::uint8_t* frozen = p.frozen.data();
  std::size_t pos = out.size();
  for (std::size_t i = begin; i < end; ++i) {
    const std::uint32_t c = cell_of_[i];
    const int cx = static_cast<int>(c % nx_);
    const int cy = static_cast<int>((c / nx_) % ny_);
    const int cz = static_cast<int>(c / (static_cast<std::uint32_t>(nx_) * ny_));
    int ys[3], zs[3], lo[2], hi[2];
    const int my = axis_cells(cy, ny_, true, ys);
    const int mz = axis_cells(cz, nz_, false, zs);
    const int mx = x_ranges(cx, lo, hi);
    // Room for every candidate, so that they are kept without a branch.
    std::size_t candidates = 0;
    for (int a = 0; a < mz; ++a)
      for (int b = 0; b < my; ++b) {
        const std::size_t row = (static_cast<std::size_t>(zs[a]) * ny_ + ys[b]) * nx_;
        for (int e = 0; e < mx; ++e) candidates += cell_start_[row + hi[e] + 1] - cell_start_[row + lo[e]];
      }
    if (out.size() < pos + candidates) out.resize(std::max(pos + candidates, out.size() + out.size() / 4));
    std::uint32_t* dst = out.data();
    const std::size_t row_begin = pos;
    const Vec3 xi = x[i];
    const std::uint32_t ii = static_cast<std::uint32_t>(i);
    const bool frozen_i = frozen[i] != 0;
    for (int a = 0; a < mz; ++a)
      for (int b = 0; b < my; ++b) {
        const std::size_t row = (static_cast<std::size_t>(zs[a]) * ny_ + ys[b]) * nx_;
        for (int e = 0; e < mx; ++e) {
          const std::uint32_t k_end = cell_start_[row + hi[e] + 1];
          for (std::uint32_t k = cell_start_[row + lo[e]]; k < k_end; ++k) {
            const std::uint32_t j = cell_items_[k];
            const double r2 = norm2(wrapped_delta(xi, x[j], lx, ly));
            // Each pair once (row min(i, j)); base spheres never interact.
            const bool keep = (j > ii) & (r2 < rc2) & !(frozen_i & (frozen[j] != 0));
            dst[pos] = j;
            pos += keep;
          }
        }
      }
    // Short rows: insertion sort.
    for (std::size_t q = row_begin + 1; q < pos; ++q) {
      const std::uint32_t v = dst[q];
      std::size_t r = q;
      for (; r > row_begin && dst[r - 1] > v; --r) dst[r] = dst[r - 1];
      dst[r] = v;
    }
    new_start_[i + 1] = static_cast<std::uint32_t>(pos - row_begin);
  }
  out.resize(pos);
}

// The compact contacts [0, contacts) (rows in row_start_, sorted) into the
// new rows (new_start_, chunk_rows_). A first pass checks that every
// contact is still listed (by chunk, on the team's threads); the rare ones
// that are not (a sphere moved by hand) are dropped, closing the gaps. A
// second pass, from the back, merges each row's contacts into its new row
// (both sorted by partner), moving each to its place (never before its
// compact position, so nothing unread is overwritten) and clearing the
// pairs between them: no index per contact is stored.
void NeighborList::carry_history(std::uint32_t contacts, ThreadTeam* team) {
  const std::size_t n = new_start_.size() - 1;
  const std::uint32_t pairs = new_start_[n];
  const int parts = static_cast<int>(chunk_rows_.size());
  auto new_rows = [&](int c) {
    return chunk_rows_[static_cast<std::size_t>(c)].data() - new_start_[block_start(n, parts, c)];
  };
  auto listed = [&](const std::uint32_t* rows_c, std::size_t i, std::uint32_t q) {
    return std::binary_search(rows_c + new_start_[i], rows_c + new_start_[i + 1], neighbor_[q]);
  };
  std::vector<std::uint32_t> gone(static_cast<std::size_t>(parts), 0);
  auto check = [&](int c) {
    const std::size_t b = block_start(n, parts, c), e = block_start(n, parts, c + 1);
    const std::uint32_t* rows_c = new_rows(c);
    std::uint32_t dropped = 0;
    for (std::size_t i = b; i < e; ++i) {
      std::uint32_t k = new_start_[i];
      const std::uint32_t k_end = new_start_[i + 1];
      for (std::uint32_t q = row_start_[i]; q < row_start_[i + 1]; ++q) {
        const std::uint32_t j = neighbor_[q];
        while (k < k_end && rows_c[k] < j) ++k;
        dropped += !(k < k_end && rows_c[k] == j);
      }
    }
    gone[static_cast<std::size_t>(c)] = dropped;
  };
  if (contacts > 0) {
    if (team) {
      team->run_chunks(parts, check);
    } else {
      for (int c = 0; c < parts; ++c) check(c);
    }
  }
  std::uint32_t kept = contacts;
  if (std::any_of(gone.begin(), gone.end(), [](std::uint32_t g) { return g > 0; })) {
    kept = 0;
    for (int c = 0; c < parts; ++c) {
      const std::size_t b = block_start(n, parts, c), e = block_start(n, parts, c + 1);
      const std::uint32_t* rows_c = new_rows(c);
      for (std::size_t i = b; i < e; ++i) {
        const std::uint32_t q_begin = row_start_[i], q_end = row_start_[i + 1];
        row_start_[i] = kept;
        for (std::uint32_t q = q_begin; q < q_end; ++q) {
          if (!listed(rows_c, i, q)) continue;
          neighbor_[kept] = neighbor_[q];
          spring_[kept] = spring_[q];
          birth_[kept] = birth_[q];
          ++kept;
        }
      }
    }
    row_start_[n] = kept;
  }
  // Shrunk first, so that growing copies only the kept contacts.
  spring_.resize(kept);
  birth_.resize(kept);
  grow(spring_, pairs);
  grow(birth_, pairs);
  grow(open_, pairs);
  // From the back, without a branch on whether a pair holds a contact.
  std::int64_t q = static_cast<std::int64_t>(kept) - 1;
  for (int c = parts - 1; c >= 0; --c) {
    const std::size_t b = block_start(n, parts, c), e = block_start(n, parts, c + 1);
    const std::uint32_t* rows_c = new_rows(c);
    for (std::size_t i = e; i-- > b;) {
      const auto q_begin = static_cast<std::int64_t>(row_start_[i]);
      for (auto k = static_cast<std::int64_t>(new_start_[i + 1]) - 1;
           k >= static_cast<std::int64_t>(new_start_[i]); --k) {
        const auto kk = static_cast<std::size_t>(k);
        const auto src = static_cast<std::size_t>(std::max<std::int64_t>(q, 0));
        const bool here = q >= q_begin && neighbor_[src] == rows_c[kk];
        const Vec3 spring = spring_[src];
        const ContactBirth birth = birth_[src];
        spring_[kk] = here ? spring : Vec3{};
        birth_[kk] = here ? birth : ContactBirth{};
        open_[kk] = here;
        q -= here;
      }
    }
  }
}

void NeighborList::build(const Particles& p, const Box& box, ThreadTeam* team) {
  if (box.lx < 2.0 * cutoff_ || box.ly < 2.0 * cutoff_)
    throw std::invalid_argument("NeighborList: box must be at least twice the cutoff wide");
  const std::size_t n = p.size();
  // The open contacts to the front (permute() has done it already).
  std::uint32_t contacts = 0;
  if (compact_) {
    contacts = static_cast<std::uint32_t>(neighbor_.size());
  } else if (valid_ && rows() == n) {
    contacts = compact_open_contacts();
  }
  bin(p, box);
  // The new rows, chunk by chunk.
  const int chunks = team ? ThreadTeam::chunks_for(team->size(), n) : 1;
  chunk_rows_.resize(static_cast<std::size_t>(chunks));
  new_start_.assign(n + 1, 0);
  auto rows_of_chunk = [&](int c) {
    auto& out = chunk_rows_[static_cast<std::size_t>(c)];
    out.clear();
    const std::size_t b = block_start(n, chunks, c), e = block_start(n, chunks, c + 1);
    // build_rows() writes row lengths to row_start_; here they go to new_start_.
    build_rows(p, box, b, e, out);
  };
  if (team) {
    team->run_chunks(chunks, rows_of_chunk);
  } else {
    rows_of_chunk(0);
  }
  for (std::size_t i = 0; i < n; ++i) new_start_[i + 1] += new_start_[i];
  if (contacts == 0) row_start_.assign(n + 1, 0);
  carry_history(contacts, team);
  const std::uint32_t pairs = new_start_[n];
  neighbor_.clear();
  grow(neighbor_, pairs);
  auto copy_chunk = [&](int c) {
    const auto& out = chunk_rows_[static_cast<std::size_t>(c)];
    const std::size_t b = block_start(n, chunks, c), e = block_start(n, chunks, c + 1);
    std::copy(out.begin(), out.end(), neighbor_.begin() + new_start_[b]);
    static_cast<void>(e);
  };
  if (team) {
    team->run_chunks(chunks, copy_chunk);
  } else {
    copy_chunk(0);
  }
  row_start_.swap(new_start_);
  x_at_build_.resize(n);
  // Floats relative to the lowest sphere: a rounding of at most 2^-24 of
  // the box or pile size per component, taken off the allowed displacement.
  build_z0_ = zmin_;
  const double zspan = n > 0 ? zmax_ - zmin_ : 0.0;
  const double margin = std::sqrt(3.0) * std::ldexp(std::max({box.lx, box.ly, zspan}), -23);
  const double limit = 0.5 * skin_ - margin;
  rebuild_limit2_ = limit > 0.0 ? limit * limit : -1.0;
  auto finish_chunk = [&](int c) {
    const std::size_t b = block_start(n, chunks, c), e = block_start(n, chunks, c + 1);
    for (std::size_t i = b; i < e; ++i)
      x_at_build_[i] = {static_cast<float>(p.x[i].x), static_cast<float>(p.x[i].y),
                        static_cast<float>(p.x[i].z - build_z0_)};
  };
  if (team) {
    team->run_chunks(chunks, finish_chunk);
  } else {
    finish_chunk(0);
  }
  compact_ = false;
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
  birth_[k] = h.birth_step >= 0 ? ContactBirth(h.birth_step, h.birth_z) : ContactBirth{};
  open_[k] = h.birth_step >= 0;
  return true;
}

}  // namespace chute
