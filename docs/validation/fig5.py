#!/usr/bin/python3
"""The paper's Fig. 5 from chute runs: Omega(h/2) against gdot(h/2) tau_l.

  python3 docs/validation/fig5.py OUT.png RESULTS_DIR...

A point per run, with the standard error of Omega(h/2) from the stretches
of the sampling (results.h5 /rheology omega_mid_block_err) as its error
bar; marker by contact law (filled for its softest kn), colour by angle. Prints a row per run:
law, kn, angle, h, mean vx, how far the kinetic energy moved over the
sample, n_c, <tau_c*>, tau_l*, kappa, beta, Omega(h/2), gdot(h/2) tau_l and
gdot(h/2) <tau_c>. gdot tau_l is in absolute time (tau_l* x t_col), so it
does not depend on how Hertzian lifetimes are normalised.
"""
import math
import sys

import chute
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    f = chute.load(path)
    spec, r, c = f.spec, f.rheology.attrs, f.contacts.attrs
    gdot = r["shear_rate_mid"]
    return {
        "name": path.rstrip("/").split("/")[-1],
        "law": spec["contact"].get("model", "HOOKE"),
        "kn": float(spec["contact"]["kn_mg_per_d"]),
        "angle": float(spec["angle_deg"]),
        "h": r["h"],
        "vx": float(f.timeseries.vx_mean[-1]),
        "ke_change": float(f.attrs.get("sample_ke_change", float("nan"))),
        "n_c": c["n_c"],
        "tau_c": c["mean_tau_star"],
        "tau_l": c["tau_l_star"],
        "kappa": r["kappa"],
        "beta": r["beta"],
        "omega": r["omega_mid"],
        "omega_err": r["omega_mid_block_err"],
        "gdot_tau_l": r["gdot_tau_l_mid"],
        "gdot_tau_c": gdot * c["mean_tau_star"] * f.attrs["t_col"],
    }


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    runs = [load(p) for p in sys.argv[2:]]
    print("| run | law, kn | theta | h | vx (end) | KE change | n_c | <tau_c*> | tau_l* | kappa | beta | Omega(h/2) | gdot tau_l | gdot <tau_c> |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in runs:
        print(f"| {r['name']} | {r['law']} {r['kn']:g} | {r['angle']:g} | {r['h']:.1f} | {r['vx']:.2f} | "
              f"{100 * r['ke_change']:+.1f}% | {r['n_c']:.2f} | {r['tau_c']:.2f} | {r['tau_l']:.1f} | "
              f"{r['kappa']:.3g} | {r['beta']:.3g} | {r['omega']:.3g} +- {r['omega_err']:.2g} | "
              f"{r['gdot_tau_l']:.3g} | {r['gdot_tau_c']:.3g} |")
    markers = {"HOOKE": "o", "HERTZ": "D"}
    # Filled: the softest kn of each law; open: the stiffer ones.
    softest = {law: min(r["kn"] for r in runs if r["law"] == law) for law in {r["law"] for r in runs}}
    angles = sorted({r["angle"] for r in runs})
    cmap = plt.get_cmap("viridis")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    colour = {a: cmap(k / max(1, len(angles) - 1)) for k, a in enumerate(angles)}
    for ax, key, label in ((axes[0], "gdot_tau_l", r"$\dot\gamma(h/2)\,\tau_l$"),
                           (axes[1], "gdot_tau_c", r"$\dot\gamma(h/2)\,\langle\tau_c\rangle$")):
        for r in runs:
            if not (r["omega"] > 0 and math.isfinite(r["omega"])):
                continue
            err = r["omega_err"] if math.isfinite(r["omega_err"]) else 0.0
            c = colour[r["angle"]]
            ax.errorbar(r[key], r["omega"], yerr=min(err, 0.95 * r["omega"]), fmt=markers[r["law"]],
                        color=c, mfc=c if r["kn"] == softest[r["law"]] else "none", ms=7, capsize=2)
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel(r"$\Omega(h/2)$")
        ax.grid(alpha=0.3)
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], ls="none", marker=markers[law], color="k", mfc="k" if kn == softest[law] else "none",
                      label=f"{law.lower()} kn={kn:g}")
               for law, kn in sorted({(r["law"], r["kn"]) for r in runs})]
    handles += [Line2D([], [], ls="none", marker="s", color=colour[a], label=f"{a:g} degrees") for a in angles]
    axes[0].legend(handles=handles, fontsize=8)
    fig.suptitle("Omega(h/2) of each run (error bar: stretches of the sampling); runs with Omega <= 0 left out")
    fig.tight_layout()
    fig.savefig(sys.argv[1], dpi=90)


if __name__ == "__main__":
    main()
