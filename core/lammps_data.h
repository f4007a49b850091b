// LAMMPS data files (atom_style sphere) in and out, so that chute can start
// from a state LAMMPS produced and hand its own states to LAMMPS, OVITO and
// the benchmark. Only what chute's model can represent is accepted:
// monodisperse spheres of d = 1 and m = 1, periodic in x and y, open in z.
#pragma once

#include <cstdint>
#include <string>

#include "core/box.h"
#include "core/particles.h"

namespace chute {

struct LammpsData {
  Box box;              // lx = xhi - xlo, ly = yhi - ylo
  Particles particles;  // sorted by LAMMPS atom id; forces and torques zero
  // The file's lower x and y bounds, subtracted from every x and y so that
  // the box starts at 0 as chute's does; z is kept as written (chute's z is
  // the height above the base plane, which no shift should change).
  double x_origin = 0.0, y_origin = 0.0;
  double zlo = -0.5, zhi = 0.5;  // the file's z bounds (LAMMPS' defaults when absent); unused by chute
  int atom_types = 0;
  std::string title;  // the file's first line
};

// Reads a LAMMPS data file of atom_style sphere, plain or gzip-compressed
// (decided from the content, not the name). It needs the header lines
// `N atoms`, `T atom types`, `xlo xhi`, `ylo yhi` (`zlo zhi` optional), a
// section `Atoms` (style hint `# sphere` or none) with lines
// `id type diameter density x y z [ix iy iz]`, and optionally a section
// `Velocities` with lines `id vx vy vz wx wy wz` for every atom; without it
// every velocity and angular velocity is zero, as LAMMPS' read_data leaves
// them. `Masses`, `Pair Coeffs` and `PairIJ Coeffs` are skipped; any other
// section is an error.
//
// Atoms of type `frozen_type` become frozen base spheres (they must be at
// rest: a frozen sphere's velocity would enter the contact damping while
// it stays put); every other type is flowing. x and y are shifted by the
// origin and, if outside the box, wrapped into it (positions already in
// [0, lx) x [0, ly) are kept bit for bit). Image flags ix, iy are read and
// dropped, as chute keeps no unwrapped positions; iz must be 0 since z is
// not periodic.
//
// Throws std::runtime_error "PATH:LINE: what is wrong" (or "PATH: ..."
// when no single line is to blame) for: an unreadable or corrupt file,
// a malformed or unknown header or section line, a wrong column count, a
// non-number or non-finite value, a missing header line or section, a
// duplicate atom id, a type outside [1, atom types], a triclinic box, an
// empty box, bonds or other non-sphere data, a diameter other than 1
// (within 1e-12), a density other than 6/pi (within 1e-6 relative, i.e.
// m = 1), a non-zero iz, or a frozen sphere that moves. Throws
// std::invalid_argument if frozen_type < 1.
LammpsData read_lammps_data(const std::string& path, int frozen_type = 2);

// Writes `particles` in `box` as a LAMMPS data file of atom_style sphere
// that LAMMPS' read_data accepts: types flowing_type and frozen_type,
// diameter 1, density 6/pi, image flags 0, and a Velocities section with
// the angular velocities. Numbers are printed with %.17g, so that reading
// the file back gives the same bits. Box x and y bounds are [0, lx) and
// [0, ly); z bounds are the lowest and highest centre -/+ 1 d (LAMMPS
// drops atoms outside a fixed z boundary). Ids are written as they are
// when all are >= 1; otherwise (chute_builder numbers from 0) every id is
// shifted by 1 - min(id), keeping their order, since LAMMPS ids start at 1.
// A path ending in ".gz" is written gzip-compressed. The file is written
// to PATH.tmp and renamed, so it is either complete or absent.
// Throws std::invalid_argument for bad types or duplicate ids and
// std::runtime_error naming the path on an I/O error.
void write_lammps_data(const std::string& path, const Box& box, const Particles& particles,
                       int flowing_type = 1, int frozen_type = 2);

}  // namespace chute
