#!/usr/bin/env python3
"""How far one run's numbers are from the next: runs that differ only in the
seed (base and initial packing), grouped, from chute results directories.

usage: seed_scatter.py OUT_PNG LABEL=DIR[,DIR...] [LABEL=DIR[,DIR...] ...]
(needs the chute Python package: python/, built into build/python). For every run it
prints n_c, <tau_c*>, tau_l*, gdot(h/2) tau_l and Omega(h/2) with the
fit's error (kappa and beta errors propagated as independent) and the
error from the fits of the sampling's stretches (/rheology/omega_mid_blocks,
where the file has them) and how far the kinetic energy and mean vx drifted
over the sampling (the sample_*_change attributes); for every group the median and range of Omega
and the mean and standard deviation of the rest. Draws Omega(h/2) against
gdot(h/2) tau_l, a point per run, the group medians joined.
"""
import math
import sys

import chute
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(path):
    f = chute.load(path)
    c, r = f.contacts.attrs, f.rheology.attrs
    blocks = f.rheology.omega_mid_blocks
    steady = bool(f.attrs["steady_reached"])
    # Relative change over the sampling along a least-squares line (results.h5).
    ke_drift, vx_drift = f.attrs["sample_ke_change"], f.attrs["sample_vx_mean_change"]
    omega = r["omega_mid"]
    # Omega = beta / (kappa gdot): relative errors of beta and kappa in quadrature.
    fit_err = abs(omega) * math.hypot(r["kappa_err"] / r["kappa"], r["beta_err"] / r["beta"]) if r["beta"] else math.nan
    return dict(path=path, n_c=c["n_c"], tau=c["mean_tau_star"], tau_l=c["tau_l_star"],
                gdot_tau_l=r["gdot_tau_l_mid"], omega=omega, fit_err=fit_err,
                block_err=r.get("omega_mid_block_err", math.nan), blocks=blocks, steady=steady,
                fit_ok=bool(r["fit_ok"]), ke_drift=ke_drift, vx_drift=vx_drift)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    out = sys.argv[1]
    groups = []
    for arg in sys.argv[2:]:
        label, _, dirs = arg.partition("=")
        groups.append((label, [load(d) for d in dirs.split(",")]))
    fig, ax = plt.subplots(figsize=(6, 4.5))
    med_x, med_y = [], []
    for label, runs in groups:
        print(f"{label}:")
        for r in runs:
            blocks = "" if r["blocks"] is None else " stretches " + " ".join(f"{b:.3g}" for b in r["blocks"])
            print(f"  {r['path']}: n_c {r['n_c']:.3f}, <tau_c*> {r['tau']:.3f}, tau_l* {r['tau_l']:.3g}, "
                  f"gdot tau_l {r['gdot_tau_l']:.3g}, Omega(h/2) {r['omega']:.3g} +- {r['fit_err']:.2g} (fit)"
                  f" +- {r['block_err']:.2g} (stretches){blocks}{'' if r['steady'] else ', not steady'}"
                  f", drift over the sampling: ke {100 * r['ke_drift']:+.1f}%, vx {100 * r['vx_drift']:+.1f}%"
                  f"{'' if r['fit_ok'] else ', NO FIT'}")
        ok = [r for r in runs if r["fit_ok"]]
        om = np.array([r["omega"] for r in ok])
        summary = {k: np.array([r[k] for r in runs]) for k in ("n_c", "tau", "tau_l", "gdot_tau_l")}
        sd = lambda a: a.std(ddof=1) if len(a) > 1 else math.nan  # noqa: E731
        print(f"  => Omega(h/2) median {np.median(om):.3g}, range {om.min():.3g}-{om.max():.3g} ({len(om)} fits); "
              + ", ".join(f"{k} {v.mean():.3g} +- {sd(v):.2g}" for k, v in summary.items()))
        x = np.array([r["gdot_tau_l"] for r in ok])
        ax.errorbar(x, om, yerr=[0 if math.isnan(r["block_err"]) else r["block_err"] for r in ok],
                    fmt="o", ms=4, capsize=2, label=label)
        med_x.append(np.median(x))
        med_y.append(np.median(om))
    ax.plot(med_x, med_y, "k--", lw=1, label="medians")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\dot\gamma(h/2)\,\tau_l$")
    ax.set_ylabel(r"$\Omega(h/2)$")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
