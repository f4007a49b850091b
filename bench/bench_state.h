// Benchmark states made from a loaded chute: tiled copies for bigger
// systems and square crops for smaller ones (for the cost-per-particle
// scaling figure only; neither is a physically prepared state).
#pragma once

#include <cstdint>

#include "core/box.h"
#include "core/particles.h"

namespace chute::bench {

struct BenchState {
  Box box;
  Particles particles;
  std::int64_t removed = 0;  // spheres dropped by crop() at the new seam
};

// k x l copies of the state side by side in x and y: box (k lx, l ly),
// copy (a, b) shifted by (a lx, b ly, 0) with ids offset by
// (b k + a) * (max id + 1). The copies start identical and decorrelate.
BenchState replicate(const Box& box, const Particles& p, int k, int l);

// The spheres with x < side and y < side, in a side x side periodic box.
// The cut is not periodic-consistent: spheres on either side of the new
// seam did not know each other, so a flowing sphere that would overlap
// another across it by more than `max_overlap` is removed (a frozen one
// is kept) rather than left to be shot away. No relaxation follows; even
// so the pile, relieved at the seam, loosens within a few hundred steps
// (bench/README.md). Throws std::invalid_argument unless
// 2.2 <= side <= the box.
BenchState crop(const Box& box, const Particles& p, double side, double max_overlap = 0.0);

}  // namespace chute::bench
