// Verlet neighbour list with a skin, built from a cell list. It is a half
// list (each pair once, in row min(i, j), rows sorted by j) in
// compressed-row form, and each pair carries its contact history in arrays
// parallel to the neighbour indices (structure of arrays: the pair loop
// reads one byte per pair to know whether a contact is open, the springs
// of touching pairs, and the birth data only when a contact opens or
// closes). History follows the pair across rebuilds and across reorderings
// of the particles (permute()).
#pragma once

#include <cstdint>
#include <vector>

#include "core/box.h"
#include "core/particles.h"

namespace chute {

class ThreadTeam;

struct ContactHistory {
  Vec3 spring;                   // tangential spring u_t, d
  std::int64_t birth_step = -1;  // step at which the overlap began; -1 when not touching
  double birth_z = 0.0;          // height of the contact midpoint at birth, d
};

// A position at the last build, in single precision, relative to
// (0, 0, build_z0()) (see NeighborList::rebuild_limit2()).
struct BuildPosition {
  float x, y, z;
};

// When a listed pair's contact began, in 8 bytes rather than 16, since a
// listed pair's history is most of the list's memory (30 B a sphere saved
// at 3.75 listed pairs): the birth step's low 32 bits, made whole again
// from any step less than 2^32 steps later (4.3e5 tau at dt = 1e-4, months
// of wall time; a contact older than that, in a pile jammed for so long,
// would count 2^32 steps too young), and the midpoint
// height in single precision (1e-5 d at 100 d, against slabs a diameter
// thick). Whether the pair touches is its open flag, not this.
struct ContactBirth {
  std::uint32_t step_low = 0;
  float z = 0.0f;

  ContactBirth() = default;
  ContactBirth(std::int64_t step, double birth_z)
      : step_low(static_cast<std::uint32_t>(step)), z(static_cast<float>(birth_z)) {}
  // The birth step, given a step `now` at or after it (by less than 2^32).
  std::int64_t step(std::int64_t now) const {
    return now - static_cast<std::int64_t>(static_cast<std::uint32_t>(now) - step_low);
  }
};

// Minimum image of a - b for positions inside the box ([0, lx) x [0, ly)):
// the same result as Box::delta, without its divisions and roundings.
inline Vec3 wrapped_delta(const Vec3& a, const Vec3& b, double lx, double ly) {
  Vec3 d = a - b;
  if (d.x > 0.5 * lx) d.x -= lx; else if (d.x < -0.5 * lx) d.x += lx;
  if (d.y > 0.5 * ly) d.y -= ly; else if (d.y < -0.5 * ly) d.y += ly;
  return d;
}

class NeighborList {
 public:
  // Pairs closer than d + skin are listed.
  explicit NeighborList(double skin);

  double skin() const { return skin_; }
  double cutoff() const { return cutoff_; }

  // True when some sphere has moved more than skin/2 since the last build
  // (or the list was never built or was invalidated).
  bool needs_rebuild(const Particles& p, const Box& box) const;
  // True when the list must be rebuilt whatever the displacements.
  bool stale(std::size_t particles) const { return !valid_ || stale_ || x_at_build_.size() != particles; }
  // Rebuilds from the current positions (inside the box: the caller wraps
  // them), keeping the history of every pair that is listed before and
  // after. With a team, the rows are built by its threads.
  void build(const Particles& p, const Box& box, ThreadTeam* team = nullptr);
  // Forces a rebuild at the next check; history is kept for pairs that stay listed.
  void invalidate() { stale_ = true; }
  // Forgets every pair and its history (for a new configuration).
  void clear();

  // The order that sorts the particles by cell (z layers outermost, then
  // y, then x; by index within a cell), order[new] = old. Positions inside
  // the box.
  std::vector<std::uint32_t> cell_order(const Particles& p, const Box& box);
  // The particles are about to be reordered, old index i becoming
  // new_index[i]: keeps the open contacts for the next build() under their
  // new indices and marks the list stale. Until that build the list holds
  // only the open contacts.
  void permute(const std::vector<std::uint32_t>& new_index);

  std::size_t rows() const { return row_start_.empty() ? 0 : row_start_.size() - 1; }
  std::uint32_t row_begin(std::size_t i) const { return row_start_[i]; }
  std::uint32_t row_end(std::size_t i) const { return row_start_[i + 1]; }
  std::uint32_t neighbor(std::uint32_t k) const { return neighbor_[k]; }
  // Pair k's history; `now` is the current step (births are kept modulo
  // 2^32 steps, see ContactBirth).
  ContactHistory history(std::uint32_t k, std::int64_t now) const {
    if (!open_[k]) return {spring_[k], -1, 0.0};
    return {spring_[k], birth_[k].step(now), birth_[k].z};
  }
  bool open(std::uint32_t k) const { return open_[k] != 0; }
  // Sets the history of pair (i, j), i < j; false if the pair is not listed.
  // The birth height is kept in single precision (ContactBirth).
  bool set_history(std::uint32_t i, std::uint32_t j, const ContactHistory& h);
  std::size_t pair_count() const { return neighbor_.size(); }
  std::int64_t build_count() const { return builds_; }

  // The arrays themselves, for the pair loop and the integrator.
  const std::uint32_t* row_starts() const { return row_start_.data(); }
  const std::uint32_t* neighbors() const { return neighbor_.data(); }
  Vec3* springs() { return spring_.data(); }
  const Vec3* springs() const { return spring_.data(); }
  // 1 where the pair's contact is open (birth step >= 0), else 0.
  std::uint8_t* open_flags() { return open_.data(); }
  ContactBirth* births() { return birth_.data(); }
  // Positions at the last build, for the displacement check: sphere i has
  // surely moved more than skin/2 when |x_i - (b.x, b.y, b.z + build_z0())|^2
  // exceeds rebuild_limit2() (skin/2 less the rounding of the stored
  // floats, about 1e-5 d for a pile 100 d high; a sphere flung 10^5 d up
  // makes the margin eat the skin, and the list is then rebuilt at every
  // step, correct but slow).
  const BuildPosition* build_positions() const { return x_at_build_.data(); }
  double build_z0() const { return build_z0_; }
  double rebuild_limit2() const { return rebuild_limit2_; }

 private:
  void bin(const Particles& p, const Box& box);
  // Moves the open contacts to the front of the arrays, in list order, and
  // makes row_start_ describe them; returns how many there are.
  std::uint32_t compact_open_contacts();
  void build_rows(const Particles& p, const Box& box, std::size_t begin, std::size_t end,
                  std::vector<std::uint32_t>& out);
  // Carries the compact contacts [0, contacts) into the new rows.
  void carry_history(std::uint32_t contacts, ThreadTeam* team);
  template <class T>
  static void grow(std::vector<T>& v, std::size_t size);

  double skin_, cutoff_;
  bool valid_ = false;  // row data describe the current particle set
  bool stale_ = false;  // rebuild requested regardless of displacements
  bool compact_ = false;  // the arrays hold only the open contacts (permute())
  std::int64_t builds_ = 0;
  // The list. Rebuilds work in place: the open contacts are compacted to
  // the front, the new rows built beside them (new_start_, chunk_rows_,
  // kept between builds), and the contacts spread out to their new places.
  std::vector<std::uint32_t> row_start_;
  std::vector<std::uint32_t> neighbor_;
  std::vector<Vec3> spring_;
  std::vector<ContactBirth> birth_;
  std::vector<std::uint8_t> open_;
  std::vector<BuildPosition> x_at_build_;
  double build_z0_ = 0.0, rebuild_limit2_ = 0.0;
  std::vector<std::uint32_t> new_start_;
  std::vector<std::vector<std::uint32_t>> chunk_rows_;  // new rows, per chunk of rows

  // Cell grid, reused between builds.
  int nx_ = 0, ny_ = 0, nz_ = 0;
  double zmin_ = 0.0, zmax_ = 0.0, cell_x_ = 0.0, cell_y_ = 0.0, cell_z_ = 0.0;
  std::vector<std::uint32_t> cell_start_;
  std::vector<std::uint32_t> cell_items_;
  std::vector<std::uint32_t> cell_of_;
};

}  // namespace chute
