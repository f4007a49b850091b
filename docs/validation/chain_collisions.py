#!/usr/bin/env python3
"""Contact durations of a sphere hitting a row of touching spheres (1D).

usage: chain_collisions.py   (needs python3-numpy). Equal masses, chute's
Hookean normal law (spring kn, dashpot on the relative velocity with the
pair's reduced mass, e_n = 0.88), no gravity: sphere 1 moves at unit speed
onto spheres 2..N, which touch and are at rest. Prints each contact's
duration in units of the binary collision time t_col. The equations are
linear while the spheres touch, so the durations do not depend on the
speed nor on kn: a multi-body collision of a given geometry lasts a fixed
multiple of t_col.
"""
import numpy as np

KN, EN = 2e5, 0.88
M_EFF = 0.5
W0 = np.sqrt(KN / M_EFF)
ZETA = -np.log(EN) / np.sqrt(np.pi**2 + np.log(EN) ** 2)
GAMMA = 2 * ZETA * W0 * M_EFF
T_COL = np.pi / (W0 * np.sqrt(1 - ZETA**2))


def durations(n, steps_per_tcol=2000, t_end=10.0):
    dt = T_COL / steps_per_tcol
    x = np.arange(n, dtype=float)
    v = np.zeros(n)
    v[0] = 1.0
    start = [None] * (n - 1)
    out = [[] for _ in range(n - 1)]
    for step in range(int(t_end * steps_per_tcol)):
        t = step * dt
        f = np.zeros(n)
        for i in range(n - 1):
            overlap = 1.0 - (x[i + 1] - x[i])
            if overlap > 0:
                if start[i] is None:
                    start[i] = t
                force = KN * overlap + GAMMA * (v[i] - v[i + 1])
                f[i] -= force
                f[i + 1] += force
            elif start[i] is not None:
                out[i].append((t - start[i]) / T_COL)
                start[i] = None
        v += f * dt
        x += v * dt
    return out


for n in (2, 3, 4):
    d = durations(n)
    print(f"{n} spheres: " + ", ".join(f"contact {i + 1}-{i + 2}: " + " ".join(f"{x:.2f}" for x in c)
                                      for i, c in enumerate(d)) + " t_col")
