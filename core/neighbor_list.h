// Verlet neighbour list with a skin, built from a cell list. It is a half
// list (each pair once, in row min(i, j)) in compressed-row form, and each
// pair carries its contact history, so springs sit next to the pair data the
// force loop reads. History follows the pair across rebuilds.
#pragma once

#include <cstdint>
#include <vector>

#include "core/box.h"
#include "core/particles.h"

namespace chute {

struct ContactHistory {
  Vec3 spring;                   // tangential spring u_t, d
  std::int64_t birth_step = -1;  // step at which the overlap began; -1 when not touching
  double birth_z = 0.0;          // height of the contact midpoint at birth, d
};

class NeighborList {
 public:
  // Pairs closer than d + skin are listed.
  explicit NeighborList(double skin);

  double skin() const { return skin_; }
  double cutoff() const { return cutoff_; }

  // True when some sphere has moved more than skin/2 since the last build
  // (or the list was never built or was invalidated).
  bool needs_rebuild(const Particles& p, const Box& box) const;
  // Rebuilds from the current positions, keeping the history of every pair
  // that is listed before and after.
  void build(const Particles& p, const Box& box);
  // Forces a rebuild at the next check; history is kept for pairs that stay listed.
  void invalidate() { stale_ = true; }
  // Forgets every pair and its history (for a new configuration).
  void clear() { valid_ = false; row_start_.clear(); neighbor_.clear(); history_.clear(); }

  std::size_t rows() const { return row_start_.empty() ? 0 : row_start_.size() - 1; }
  std::uint32_t row_begin(std::size_t i) const { return row_start_[i]; }
  std::uint32_t row_end(std::size_t i) const { return row_start_[i + 1]; }
  std::uint32_t neighbor(std::uint32_t k) const { return neighbor_[k]; }
  ContactHistory& history(std::uint32_t k) { return history_[k]; }
  const ContactHistory& history(std::uint32_t k) const { return history_[k]; }
  // Sets the history of pair (i, j), i < j; false if the pair is not listed.
  bool set_history(std::uint32_t i, std::uint32_t j, const ContactHistory& h);
  std::size_t pair_count() const { return neighbor_.size(); }
  std::int64_t build_count() const { return builds_; }

 private:
  void bin(const Particles& p, const Box& box);

  double skin_, cutoff_;
  bool valid_ = false;  // row data describe the current particle set
  bool stale_ = false;  // rebuild requested regardless of displacements
  std::int64_t builds_ = 0;
  std::vector<std::uint32_t> row_start_;
  std::vector<std::uint32_t> neighbor_;
  std::vector<ContactHistory> history_;
  std::vector<Vec3> x_at_build_;

  // Cell grid, reused between builds.
  int nx_ = 0, ny_ = 0, nz_ = 0;
  double zmin_ = 0.0, cell_x_ = 0.0, cell_y_ = 0.0, cell_z_ = 0.0;
  std::vector<std::uint32_t> cell_start_;
  std::vector<std::uint32_t> cell_items_;
  std::vector<std::uint32_t> cell_of_;
};

}  // namespace chute
