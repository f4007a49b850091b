// Trajectory snapshots in the text format of LAMMPS `dump custom`, which
// OVITO (and LAMMPS' own tools) open directly.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "core/box.h"
#include "core/particles.h"

namespace chute {

class LammpsDumpWriter {
 public:
  // Creates (or truncates) `path`; with append = true adds to an existing
  // file instead, for a run continued from a checkpoint.
  // Throws std::runtime_error naming the path if it cannot be opened.
  explicit LammpsDumpWriter(const std::string& path, bool append = false);
  ~LammpsDumpWriter();
  LammpsDumpWriter(const LammpsDumpWriter&) = delete;
  LammpsDumpWriter& operator=(const LammpsDumpWriter&) = delete;

  // Appends one snapshot and flushes it, so that a viewer sees every
  // complete snapshot while the run goes on:
  //   ITEM: TIMESTEP / step
  //   ITEM: NUMBER OF ATOMS / N
  //   ITEM: BOX BOUNDS pp pp ff / 0 lx / 0 ly / zlo zhi
  //   ITEM: ATOMS id type x y z vx vy vz wx wy wz / one line per sphere
  // z bounds are the lowest and highest sphere surface (centre -/+ d/2; -d/2
  // to d/2 when there are no spheres). Type is frozen_type for base spheres,
  // flowing_type otherwise; ids are chute's. Values are printed with 9
  // significant digits (float precision: enough to view and analyse, half
  // the size of exact doubles; use write_lammps_data for exact states).
  // Throws std::runtime_error naming the path on a write error.
  void write(std::int64_t step, const Box& box, const Particles& particles,
             int flowing_type = 1, int frozen_type = 2);

  const std::string& path() const { return path_; }
  std::int64_t snapshots() const { return snapshots_; }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  std::int64_t snapshots_ = 0;
};

}  // namespace chute
