#!/usr/bin/env python3
"""How far a run's sampling was from its steady flow: fits
vx(t) = v_inf - A exp(-t / T) to the mean flow velocity of /timeseries from
T_FROM on (default 200 tau, past the start-up), and prints the relaxation
time T, the steady speed v_inf the fit extrapolates to, the mean vx over the
sampling against it, and the same fit made from the equilibration alone
(T_FROM to the start of sampling), which says whether the extrapolation
predicts rather than describes.

usage: relaxation.py [--from T_FROM] DIR [DIR ...]   (needs the chute Python package)

A flow relaxing with time constant T changes by about gap * W / T per window
of length W, so the steady test (neighbouring windows within a tolerance)
passes flows still gap = tolerance * T / W from steady; this shows it.
"""
import sys

import chute
import numpy as np


T_GRID = np.arange(10.0, 3000.0, 5.0)


def fit(t, v):
    """Least squares over T on a grid (v_inf and A linear at each T)."""
    best = None
    for tau in T_GRID:
        x = np.vstack([np.ones_like(t), -np.exp(-(t - t[0]) / tau)]).T
        c, *_ = np.linalg.lstsq(x, v, rcond=None)
        r = ((x @ c - v) ** 2).sum()
        if best is None or r < best[0]:
            best = (r, tau, c[0])
    return best[1], best[2]


def main():
    args = sys.argv[1:]
    t_from = 200.0
    if args[:1] == ["--from"]:
        t_from, args = float(args[1]), args[2:]
    if not args:
        sys.exit(__doc__)
    for d in args:
        f = chute.load(d)
        t, v = f.timeseries.t, f.timeseries.vx_mean
        start = (f.attrs["steps_equilibrate"] - 0.5) * f.attrs["dt"]
        late, before, sample = t >= t_from, (t >= t_from) & (t < start), t >= start
        if before.sum() < 10 or sample.sum() < 3:
            print(f"{d}: too few samples after {t_from:g} tau (sampling from {start:.4g} tau)")
            continue
        tau, v_inf = fit(t[late], v[late])
        tau_b, v_inf_b = fit(t[before], v[before])
        mean = v[sample].mean()
        if tau >= T_GRID[-1] or tau_b >= T_GRID[-1]:
            # No time constant within reach: the series wanders rather than relaxes.
            print(f"{d}: no relaxation within {T_GRID[-1]:.0f} tau (sampled mean vx {mean:.3g}); "
                  f"its fluctuations dominate")
            continue
        print(f"{d}: T = {tau:.0f} tau, v_inf = {v_inf:.3g}; sampled mean vx {mean:.3g} "
              f"({100 * (mean / v_inf - 1):+.1f}% of v_inf); from the equilibration alone: "
              f"T = {tau_b:.0f} tau, v_inf = {v_inf_b:.3g}")


if __name__ == "__main__":
    main()
