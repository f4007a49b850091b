#!/usr/bin/python3
"""chute's depth profiles and rheology fit, computed from a trajectory dump.

For a flow run by another code (LAMMPS) or by chute itself, from LAMMPS
"dump custom" frames holding at least id, type, z and vx (chute's own dumps
hold them too). The frames are treated as chute treats its profile samples:
phi(z) from the exact volume of each flowing sphere inside each slab, vx(z)
the mean over the sphere centres in the slab, sigma_xz from the weight of
the material above, the pile height h where phi falls to half its bulk
value, then docs/model.md's least-squares fit of sigma = kappa gdot^2 + beta gdot
to vx(z) over the bulk [0.2 h, 0.8 h] (the vx integral of gdot(sigma), as
core/rheology.cc fits it), Omega(h/2), and the fit of each of four
consecutive stretches of the frames for Omega's standard error.

  python3 docs/validation/dump_rheology.py DUMP [--theta 22] [--after-step S]
          [--results results.h5]

--after-step S keeps the frames of steps after S (chute's sampling begins
after its last equilibration step; chute's dumps also hold the equilibration,
and LAMMPS dumps the state at the dump command). --results compares with the
figures chute wrote for the same frames (its results.h5), as a check of
this script.
"""
import argparse
import math
import sys

import numpy as np
from scipy.optimize import least_squares

RADIUS = 0.5
SOLID_DENSITY = 6.0 / math.pi  # m / (pi d^3 / 6), m = d = 1


def frames(path):
    """(step, lx, ly, z, vx) of the type-1 (flowing) spheres, frame by frame."""
    with open(path) as f:
        while True:
            line = f.readline()
            if not line:
                return
            if not line.startswith("ITEM: TIMESTEP"):
                continue
            step = int(f.readline())
            assert f.readline().startswith("ITEM: NUMBER OF ATOMS")
            n = int(f.readline())
            assert f.readline().startswith("ITEM: BOX BOUNDS")
            bounds = [list(map(float, f.readline().split())) for _ in range(3)]
            cols = f.readline().split()[2:]
            rows = np.array([f.readline().split() for _ in range(n)], dtype=float)
            t = rows[:, cols.index("type")]
            keep = t == 1
            yield (step, bounds[0][1] - bounds[0][0], bounds[1][1] - bounds[1][0],
                   rows[keep, cols.index("z")], rows[keep, cols.index("vx")])


def slab_volumes(z, nslabs, dz):
    """Volume of each sphere inside each slab [k dz, (k+1) dz), summed."""
    vol = np.zeros(nslabs)
    for k in range(nslabs):
        lo, hi = k * dz, (k + 1) * dz
        a = np.maximum(lo - z, -RADIUS)
        b = np.minimum(hi - z, RADIUS)
        ok = b > a
        prim = lambda u: RADIUS * RADIUS * u - u ** 3 / 3.0
        vol[k] = math.pi * np.sum(prim(b[ok]) - prim(a[ok]))
    return vol


class Profile:
    def __init__(self, nslabs, dz):
        self.dz, self.n = dz, nslabs
        self.vol = np.zeros(nslabs)
        self.count = np.zeros(nslabs)
        self.vsum = np.zeros(nslabs)
        self.samples = 0

    def add(self, z, vx):
        self.vol += slab_volumes(z, self.n, self.dz)
        k = np.floor(z[z >= 0] / self.dz).astype(int)
        np.add.at(self.count, k, 1.0)
        np.add.at(self.vsum, k, vx[z >= 0])
        self.samples += 1

    def result(self, lx, ly, theta):
        """z, phi, vx, sigma_xz over the slabs from the lowest to the highest
        that held a sphere centre (as core/profiles.cc trims them)."""
        phi = self.vol / (self.samples * lx * ly * self.dz)
        occupied = np.nonzero(self.count)[0]
        a, b = occupied[0], occupied[-1] + 1
        z = (np.arange(self.n) + 0.5) * self.dz
        vx = np.where(self.count > 0, self.vsum / np.maximum(self.count, 1), 0.0)
        z, phi, vx = z[a:b], phi[a:b], vx[a:b]
        sigma = np.zeros(len(z))
        above = 0.0
        for k in range(len(z) - 1, -1, -1):
            sigma[k] = (above + 0.5 * phi[k] * self.dz) * SOLID_DENSITY * math.sin(math.radians(theta))
            above += phi[k] * self.dz
        return z, phi, vx, sigma


def pile_height(z, phi):
    peak = phi.max()
    top = len(z) - 1
    while top > 0 and phi[top] < 0.01 * peak:
        top -= 1
    sel = (z[: top + 1] >= 0.2 * z[top]) & (z[: top + 1] <= 0.8 * z[top])
    half = 0.5 * (phi[: top + 1][sel].mean() if sel.any() else peak)
    for k in range(top, 0, -1):
        if phi[k - 1] >= half and phi[k] < half:
            f = (phi[k - 1] - half) / (phi[k - 1] - phi[k])
            return z[k - 1] + f * (z[k] - z[k - 1])
    return z[top]


def gdot(kappa, beta, sigma):
    disc = np.sqrt(beta * beta + 4.0 * kappa * sigma)
    return 2.0 * sigma / (beta + disc) if beta >= 0 else (disc - beta) / (2.0 * kappa)


def fit(z_all, vx_all, sigma_all, z_lo, z_hi):
    """(kappa, kappa_err, beta, beta_err) or None, as core/rheology.cc."""
    sel = (z_all >= z_lo) & (z_all <= z_hi) & (sigma_all > 0)
    z, v, s = z_all[sel], vx_all[sel], sigma_all[sel]
    if len(z) < 4:
        return None

    def model(p):
        g = gdot(math.exp(p[1]), p[2], s)
        return p[0] + np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(z))])

    root = np.concatenate([[0.0], np.cumsum(0.5 * (np.sqrt(s[1:]) + np.sqrt(s[:-1])) * np.diff(z))])
    lin = np.linalg.lstsq(np.c_[np.ones(len(z)), root], v, rcond=None)[0]
    if not lin[1] > 0:
        return None
    r = least_squares(lambda p: model(p) - v, [lin[0], math.log(1.0 / lin[1] ** 2), 0.0],
                      method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    cost = float(np.sum(r.fun ** 2))
    cov = np.linalg.inv(r.jac.T @ r.jac) * cost / max(1, len(z) - 3)
    kappa = math.exp(r.x[1])
    kappa_err = kappa * math.sqrt(max(0.0, cov[1, 1]))
    beta, beta_err = r.x[2], math.sqrt(max(0.0, cov[2, 2]))
    if not (kappa > 1e-12 and kappa_err < kappa and math.isfinite(beta_err)):
        return None
    return kappa, kappa_err, beta, beta_err


def omega_mid(z, sigma, h, f):
    s_mid = np.interp(0.5 * h, z, sigma)
    return f[2] / (f[0] * gdot(f[0], f[2], s_mid))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dump")
    ap.add_argument("--theta", type=float, default=22.0)
    ap.add_argument("--after-step", type=int, default=-1)
    ap.add_argument("--stretches", type=int, default=4)
    ap.add_argument("--results", help="chute's results.h5 of the same frames, to compare")
    args = ap.parse_args()

    data = [d[1:] for d in frames(args.dump) if d[0] > args.after_step]
    lx, ly = data[0][0], data[0][1]
    nslabs = int(math.ceil(max(d[2].max() for d in data) + RADIUS)) + 1
    whole = Profile(nslabs, 1.0)
    parts = [Profile(nslabs, 1.0) for _ in range(args.stretches)]
    for i, (_, _, z, vx) in enumerate(data):
        whole.add(z, vx)
        parts[i * args.stretches // len(data)].add(z, vx)
    z, phi, vx, sigma = whole.result(lx, ly, args.theta)
    h = pile_height(z, phi)
    z_lo, z_hi = 0.2 * h, 0.8 * h
    f = fit(z, vx, sigma, z_lo, z_hi)
    sel = (z >= z_lo) & (z <= z_hi)
    print(f"{args.dump}: {len(data)} frames, {lx:g} x {ly:g} d base, h = {h:.3f} d, "
          f"mean vx {vx[sel].mean():.3f} over the bulk, bulk phi {phi[sel].min():.3f}-{phi[sel].max():.3f}")
    if f is None:
        print("  no fit (kappa not known to within 100%)")
        return
    om = omega_mid(z, sigma, h, f)
    blocks = []
    for p in parts:
        pz, _, pvx, ps = p.result(lx, ly, args.theta)
        pf = fit(pz, pvx, ps, z_lo, z_hi)
        blocks.append(omega_mid(pz, ps, h, pf) if pf else float("nan"))
    good = [b for b in blocks if math.isfinite(b)]
    err = np.std(good, ddof=1) / math.sqrt(len(good)) if len(good) >= 2 else float("nan")
    print(f"  kappa {f[0]:.4g} +- {f[1]:.2g}, beta {f[2]:.4g} +- {f[3]:.2g}, "
          f"Omega(h/2) {om:.4g} +- {err:.2g} (stretches: {', '.join(f'{b:.3g}' for b in blocks)})")
    if args.results:
        import os

        import chute
        # --results names results.h5 or its directory.
        res = chute.load(os.path.dirname(args.results) if args.results.endswith(".h5") else args.results)
        rh = res.rheology.attrs
        print(f"  chute's results.h5: h = {rh['h']:.3f} d, kappa {rh['kappa']:.4g} +- {rh['kappa_err']:.2g}, "
              f"beta {rh['beta']:.4g} +- {rh['beta_err']:.2g}, Omega(h/2) {rh['omega_mid']:.4g} "
              f"+- {rh['omega_mid_block_err']:.2g} (stretches: "
              f"{', '.join(f'{b:.3g}' for b in res.rheology.omega_mid_blocks)})")
        rel = lambda a, b: abs(a - b) / abs(b)
        print(f"  this script against chute: h {rel(h, rh['h']):.1e}, kappa {rel(f[0], rh['kappa']):.1e}, "
              f"beta {rel(f[2], rh['beta']):.1e}, Omega(h/2) {rel(om, rh['omega_mid']):.1e} relative")


if __name__ == "__main__":
    sys.exit(main())
