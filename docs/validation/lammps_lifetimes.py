#!/usr/bin/env python3
"""Set LAMMPS's contact lifetimes (fix pair/tracker, docs/validation/in.lammps_lifetimes) beside
chute's from the same starting state (docs/validation/lifetimes_kn*.json).

    python3 docs/validation/lammps_lifetimes.py RESULTS_DIR LAMMPS.dump [--png OUT.png]

Both runs start from the same LAMMPS data file with no spring history. chute samples from
run.equilibrate_tau to the end; the same window is cut from the LAMMPS contacts: only contacts born
at or after its start and ended before its end count (the others are censored in both). Bulk
contacts are flowing-flowing pairs in chute's bulk band [bulk_z_lo, bulk_z_hi] of the results file;
LAMMPS reports a pair's midpoint as the contact ends, chute as it begins (a few t_col apart, a
fraction of a diameter). LAMMPS's lifetimes go on chute's bins of the same run, and normalisation
and tau_l follow chute (core/histogram.cc): density over all contacts, tau_l = upper edge of the
last linear bin whose density reaches 1e-3.
"""
import argparse
import json

import chute
import numpy as np


def lammps_lifetimes(path):
    """(created, broken, z) of every contact in a dump of f_trk columns id1 id2 created broken total z."""
    rows = []
    with open(path) as f:
        reading = False
        for line in f:
            if line.startswith("ITEM:"):
                reading = line.startswith("ITEM: ENTRIES")
                continue
            if reading:
                rows.append(line.split())
    a = np.array(rows, dtype=float).reshape(-1, 6)
    # With newton off a pair across a periodic boundary is in the list of both its spheres (each
    # sees the other's ghost), and the tracker reports its end twice: keep one per (pair, birth).
    lo, hi = np.minimum(a[:, 0], a[:, 1]), np.maximum(a[:, 0], a[:, 1])
    _, first = np.unique(np.stack([lo, hi, a[:, 2]], axis=1), axis=0, return_index=True)
    a = a[np.sort(first)]
    return a[:, 2], a[:, 3], a[:, 5]


def summary(tau_star, edges, threshold=1e-3):
    """chute's statistics of lifetimes on chute's own linear bins (core/lifetime_observer.cc: whole
    steps of dt / t_col each, edges half a step off the values, so that no value sits on an edge)."""
    counts, _ = np.histogram(tau_star, bins=edges)
    density = counts / (len(tau_star) * np.diff(edges))
    above = np.nonzero(density >= threshold)[0]
    return {
        "count": len(tau_star),
        "mean_tau_star": float(np.mean(tau_star)),
        "max_tau_star": float(np.max(tau_star)),
        "tau_l_star": float(edges[above[-1] + 1]) if len(above) else 0.0,
        "peak_tau_star": float(0.5 * (edges[np.argmax(counts)] + edges[np.argmax(counts) + 1])),
        "fraction_above_10": float(np.mean(tau_star > 10.0)),
    }, density


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("results")
    ap.add_argument("dump")
    ap.add_argument("--png")
    args = ap.parse_args()

    f = chute.load(args.results)
    t_col = float(f.attrs["t_col"])
    dt = float(f.attrs["dt"])
    c = f.contacts
    z_lo, z_hi = float(c["bulk_z_lo"]), float(c["bulk_z_hi"])
    steps_eq = int(f.attrs["steps_equilibrate"])
    steps_sample = int(f.attrs["steps_sample"])
    chute_stats = {k: float(c[k]) for k in ("count", "mean_tau_star", "max_tau_star", "tau_l_star")}
    chute_edges = c.tau_star_edges
    chute_density = c.tau_star_density
    slab_z = c.slab_z
    slab_mean = c.slab_mean_tau_star
    slab_count = c.slab_count
    ts = f.timeseries
    t, vx, nc = ts.t, ts.vx_mean, ts.n_c
    t0, t1 = steps_eq * dt, (steps_eq + steps_sample) * dt

    created, broken, z = lammps_lifetimes(args.dump)
    # Per 1 d slab of depth (chute: at birth; LAMMPS: as the contact ends), over the whole pile.
    window = (created >= t0 - dt / 2) & (broken <= t1 + dt / 2)
    all_tau = np.rint((broken[window] - created[window]) / dt) * dt / t_col
    width = slab_z[1] - slab_z[0] if len(slab_z) > 1 else 1.0
    k = np.floor((z[window] - (slab_z[0] - 0.5 * width)) / width).astype(np.int64)
    inside = (k >= 0) & (k < len(slab_z))
    n = np.bincount(k[inside], minlength=len(slab_z))
    total = np.bincount(k[inside], weights=all_tau[inside], minlength=len(slab_z))
    slab_lmp = np.where(n > 0, total / np.maximum(n, 1), np.nan)
    keep = window & (z >= z_lo) & (z <= z_hi)
    tau_star = np.rint((broken[keep] - created[keep]) / dt) * dt / t_col
    lmp, density = summary(tau_star, chute_edges)
    k = np.argmax(chute_density)
    chute_stats["peak_tau_star"] = float(0.5 * (chute_edges[k] + chute_edges[k + 1]))
    # (on the linear bins: the few beyond their end, tau_c* > 100, are left out)
    widths = np.diff(chute_edges)
    chute_stats["fraction_above_10"] = float(np.sum((chute_density * widths)[chute_edges[:-1] >= 10.0]))

    sampling = t >= t0
    print(f"window {t0:.3f}-{t1:.3f} tau, bulk z in [{z_lo:.2f}, {z_hi:.2f}], t_col {t_col:.6g}, dt {dt:.6g}")
    print(f"chute mean vx over the window {np.mean(vx[sampling]):.2f}, n_c {np.mean(nc[sampling]):.3f}")
    print(f"{'':18s}{'chute':>12s}{'LAMMPS':>12s}{'ratio':>8s}")
    for k in ("count", "mean_tau_star", "max_tau_star", "tau_l_star", "peak_tau_star", "fraction_above_10"):
        print(f"{k:18s}{chute_stats[k]:12.4g}{lmp[k]:12.4g}{chute_stats[k] / lmp[k]:8.3f}")

    bulk = (slab_z >= z_lo) & (slab_z <= z_hi) & (slab_count > 1000)
    diff = np.abs(slab_mean[bulk] / slab_lmp[bulk] - 1.0)
    print(f"<tau_c*> per 1 d slab over the bulk: chute {np.min(slab_mean[bulk]):.3f}-{np.max(slab_mean[bulk]):.3f}, "
          f"LAMMPS {np.nanmin(slab_lmp[bulk]):.3f}-{np.nanmax(slab_lmp[bulk]):.3f}; "
          f"slab by slab within {100 * np.nanmax(diff):.1f}% (median {100 * np.nanmedian(diff):.1f}%)")

    if args.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(1, 3, figsize=(13, 3.6))
        # The peak on the fine bins, the tail on bins 20 times as wide (fewer empty ones).
        for a, xmax, merge in zip(ax[:2], (6.0, 100.0), (1, 20)):
            for e, d, label, ls in ((chute_edges, chute_density, "chute", "-"),
                                    (chute_edges, density, "LAMMPS pair/tracker", "--")):
                m = (len(d) // merge) * merge
                d = d[:m].reshape(-1, merge).mean(axis=1)
                e = e[: m + 1 : merge]
                a.semilogy(0.5 * (e[1:] + e[:-1]), d, label=label, lw=1.1, ls=ls)
            a.set_xlim(0, xmax)
            a.set_ylim(1e-5, 2)
            a.set_xlabel("tau_c / t_col")
        ax[0].set_ylabel("P(tau_c*)")
        ax[0].legend()
        shown = slab_count > 1000
        ax[2].plot(slab_z[shown], slab_mean[shown], label="chute (z at birth)", lw=1.2)
        ax[2].plot(slab_z[shown], slab_lmp[shown], label="LAMMPS (z at the end)", lw=1.0, ls="--")
        ax[2].axvspan(z_lo, z_hi, color="0.9", zorder=0, label="bulk")
        ax[2].set_xlabel("z (d)")
        ax[2].set_ylabel("<tau_c*> per slab")
        ax[2].set_ylim(bottom=0)
        ax[2].legend()
        kn = spec_kn(args.results)
        fig.suptitle(f"contact lifetimes, chute and LAMMPS from the same state, kn = {kn:g} mg/d (P: bulk)")
        fig.tight_layout()
        fig.savefig(args.png, dpi=110)


def spec_kn(results):
    with open(f"{results}/spec.json") as f:
        return float(json.load(f)["contact"]["kn_mg_per_d"])


if __name__ == "__main__":
    main()
