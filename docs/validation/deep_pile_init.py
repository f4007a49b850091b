#!/usr/bin/env python3
"""Give a settled chute state the velocity profile of a measured rheology.

usage: deep_pile_init.py IN.data OUT.data THETA_DEG KAPPA BETA V_BASE

A 90 d deep pile started from rest needs thousands of tau to build its
flow (the momentum has to diffuse through the whole depth), far more than
a deep run can afford at kn = 2e5 on two cores. So the deep runs start
from a settled pile (chute's DIR/final.data, atom_style sphere, base
spheres of type 2) whose flowing spheres get vx(z) from the rheology
fitted at h = 37 d and the same angle: for sigma = kappa gdot^2 + beta
gdot with sigma_xz(z) = rho_p g sin(theta) * (integral of phi above z),
gdot(z) = (-beta + sqrt(beta^2 + 4 kappa sigma_xz)) / (2 kappa) and
vx(z) = V_BASE + integral of gdot from the base up (docs/model.md's fit). vy,
vz and the spins are set to zero. This is only a starting guess: the run
must still meet chute's steady criterion and is sampled after it, so a
wrong guess costs time, not the result (docs/validation.md says how far
each run moved from it).
"""
import math
import sys

import numpy as np


def read_data(path):
    lines = open(path).read().split("\n")
    atoms_at = next(i for i, l in enumerate(lines) if l.strip().startswith("Atoms"))
    vel_at = next(i for i, l in enumerate(lines) if l.strip().startswith("Velocities"))
    n = next(int(l.split()[0]) for l in lines if l.strip().endswith(" atoms"))
    atoms = [lines[atoms_at + 2 + k].split() for k in range(n)]
    vels = [lines[vel_at + 2 + k].split() for k in range(n)]
    return lines, atoms_at, vel_at, atoms, vels


def main():
    if len(sys.argv) != 7:
        sys.exit(__doc__)
    src, dst = sys.argv[1], sys.argv[2]
    theta, kappa, beta, v_base = (float(a) for a in sys.argv[3:7])
    lines, atoms_at, vel_at, atoms, vels = read_data(src)
    # atom_style sphere: id type diameter density x y z [ix iy iz]
    flowing = np.array([a[1] != "2" for a in atoms])
    z = np.array([float(a[6]) for a in atoms])
    base_top = z[~flowing].max() + 0.5
    lx = next(float(l.split()[1]) - float(l.split()[0]) for l in lines if "xlo xhi" in l)
    ly = next(float(l.split()[1]) - float(l.split()[0]) for l in lines if "ylo yhi" in l)

    # phi(z) on 0.5 d slabs by sphere centres (a starting guess needs no more),
    # the weight above each slab, then gdot and vx upward from the base.
    dz = 0.5
    edges = np.arange(base_top - 1.0, z.max() + 1.0 + dz, dz)
    counts, _ = np.histogram(z[flowing], bins=edges)
    phi = counts * (math.pi / 6.0) / (lx * ly * dz)
    rho_p = 6.0 / math.pi
    above = np.cumsum(phi[::-1])[::-1] * dz  # integral of phi from each slab's bottom up
    sigma = rho_p * math.sin(math.radians(theta)) * above
    gdot = (-beta + np.sqrt(beta * beta + 4.0 * kappa * sigma)) / (2.0 * kappa)
    v_edges = v_base + np.concatenate([[0.0], np.cumsum(gdot * dz)])
    vx = np.interp(z, edges, v_edges)

    for k, v in enumerate(vels):
        # Velocities: id vx vy vz wx wy wz
        if flowing[k]:
            vels[k] = [v[0], f"{vx[k]:.17g}", "0", "0", "0", "0", "0"]
    for k, v in enumerate(vels):
        lines[vel_at + 2 + k] = " ".join(v)
    open(dst, "w").write("\n".join(lines))
    top = z[flowing].max()
    print(f"{dst}: {flowing.sum()} flowing, base top {base_top:.2f} d, highest centre {top:.1f} d, "
          f"vx from {v_base:.2f} to {vx[flowing].max():.1f} sqrt(gd)")


if __name__ == "__main__":
    main()
