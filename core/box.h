// The simulation domain: periodic in x (flow) and y (vorticity), open in z.
#pragma once

#include <cmath>

#include "core/vec3.h"

namespace chute {

struct Box {
  double lx = 20.0;  // d
  double ly = 20.0;  // d

  // Minimum-image separation a - b.
  Vec3 delta(const Vec3& a, const Vec3& b) const {
    Vec3 d = a - b;
    d.x -= lx * std::nearbyint(d.x / lx);
    d.y -= ly * std::nearbyint(d.y / ly);
    return d;
  }
  // Wrap for a position at most one box length outside [0, lx) x [0, ly).
  Vec3 wrap_once(Vec3 p) const {
    if (p.x >= lx) p.x -= lx; else if (p.x < 0.0) p.x += lx;
    if (p.y >= ly) p.y -= ly; else if (p.y < 0.0) p.y += ly;
    // x + lx can round to exactly lx for a tiny negative x.
    if (p.x >= lx) p.x = 0.0;
    if (p.y >= ly) p.y = 0.0;
    return p;
  }
  // Position mapped into [0, lx) x [0, ly).
  Vec3 wrap(Vec3 p) const {
    p.x -= lx * std::floor(p.x / lx);
    p.y -= ly * std::floor(p.y / ly);
    // floor can round a tiny negative value up to exactly lx.
    if (p.x >= lx) p.x -= lx;
    if (p.y >= ly) p.y -= ly;
    return p;
  }
};

}  // namespace chute
