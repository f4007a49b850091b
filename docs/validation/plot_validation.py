#!/usr/bin/env python3
"""Figures and numbers for docs/validation.md from chute results directories.

usage: plot_validation.py [--tag TAG] OUT_PNG_DIR RESULTS_DIR...   (needs
the chute Python package, python/, built into build/python). For each run it prints the
steady-state time, h, n_c, <tau_c*>, tau_l*, tau*_max, the Bagnold fit of
vx(z) and Omega(h/2); it draws P(tau_c*) (linear and log), vx(z) with the
Bagnold curve, Omega(z), the approach to steady state, and (the paper's
Fig. 5) Omega(h/2) against gdot(h/2) tau_l and gdot(h/2) <tau_c>, a point
per run. Figures are named chute_validation[_TAG].png,
chute_transient[_TAG].png, chute_omega[_TAG].png.
"""
import sys

import chute
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(path):
    f = chute.load(path)
    p, c, r = f.profiles, f.contacts, f.rheology
    run = {k: f.attrs[k] for k in ("steady_reached", "steady_time", "steps_equilibrate", "steps_sample", "dt", "t_col")}
    run.update(path=path, name=path.rstrip("/").split("/")[-1])
    run.update({k: p[k] for k in ("z", "phi", "vx", "shear_rate", "sigma_xz", "omega")})
    run.update({k: c[k] for k in ("tau_star_edges", "tau_star_density", "tau_star_log_edges", "tau_star_log_density")})
    run.update(contacts=c.attrs, rheology=r.attrs)
    run.update(t=f.timeseries.t, vx_mean=f.timeseries.vx_mean)
    return run


def bagnold(run):
    """Least squares of vx = A [h^1.5 - (h - z)^1.5] + v_s over the bulk."""
    h = run["rheology"]["h"]
    z, v = run["z"], run["vx"]
    m = (z >= 0.2 * h) & (z <= 0.8 * h)
    x = np.vstack([h**1.5 - (h - z[m]) ** 1.5, np.ones(m.sum())]).T
    (a, vs), *_ = np.linalg.lstsq(x, v[m], rcond=None)
    pred = x @ np.array([a, vs])
    r2 = 1 - ((v[m] - pred) ** 2).sum() / ((v[m] - v[m].mean()) ** 2).sum()
    return a, vs, r2


def main():
    args = sys.argv[1:]
    tag = ""
    if args[:1] == ["--tag"]:
        tag, args = "_" + args[1], args[2:]
    out, paths = args[0], args[1:]
    runs = [load(p) for p in paths]
    fig, ax = plt.subplots(2, 2, figsize=(10, 8))
    for run in runs:
        c, r = run["contacts"], run["rheology"]
        a, vs, r2 = bagnold(run)
        steady = f"{run['steady_time']:.0f} tau" if run["steady_reached"] else "not detected"
        print(f"{run['name']}: steady {steady}; equilibrated {run['steps_equilibrate'] * run['dt']:.0f} tau, "
              f"sampled {run['steps_sample'] * run['dt']:.0f} tau; h = {r['h']:.1f} d; n_c = {c['n_c']:.2f}; "
              f"<tau_c*> = {c['mean_tau_star']:.2f}; tau_l* = {c['tau_l_star']:.3g}; "
              f"tau*_max = {c['max_tau_star']:.3g}; {c['count']} bulk contacts ({c['censored']} censored); "
              f"Bagnold A = {a:.4f}, v_s = {vs:.3f}, R^2 = {r2:.4f}; kappa = {r['kappa']:.3g} +- {r['kappa_err']:.2g}, "
              f"beta = {r['beta']:.3g} +- {r['beta_err']:.2g}, Omega(h/2) = {r['omega_mid']:.3g}, "
              f"gdot(h/2) tau_l = {r['gdot_tau_l_mid']:.3g}")
        e, d = run["tau_star_edges"], run["tau_star_density"]
        ax[0, 0].plot(0.5 * (e[1:] + e[:-1]), d, label=run["name"])
        e, d = run["tau_star_log_edges"], run["tau_star_log_density"]
        centre = np.sqrt(e[1:] * e[:-1])
        ax[0, 1].loglog(centre[d > 0], d[d > 0], "o-", ms=3, label=run["name"])
        h = r["h"]
        zz = np.linspace(0, h, 100)
        ax[1, 0].plot(run["vx"], run["z"], "o", ms=4, label=f"{run['name']} (R^2 {r2:.3f})")
        ax[1, 0].plot(a * (h**1.5 - (h - zz) ** 1.5) + vs, zz, "-", lw=1)
        m = (run["z"] >= 0.2 * h) & (run["z"] <= 0.8 * h)
        ax[1, 1].semilogx(np.abs(run["omega"][m]), run["z"][m] / h, "o-", ms=4, label=run["name"])
    ax[0, 0].set(xlim=(0, 10), xlabel="tau_c* = tau_c / t_col", ylabel="P(tau_c*)", title="lifetimes, bulk (linear bins)")
    ax[0, 1].set(xlabel="tau_c*", ylabel="P(tau_c*)", title="lifetimes, bulk (log bins)")
    ax[1, 0].set(xlabel="vx / sqrt(gd)", ylabel="z / d", title="velocity; lines: A[h^1.5-(h-z)^1.5]+v_s")
    ax[1, 1].set(xlabel="|Omega(z)|", ylabel="z / h", title="Omega = beta / (kappa gdot) in the bulk")
    for a_ in ax.flat:
        a_.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(f"{out}/chute_validation{tag}.png", dpi=90)

    fig, ax = plt.subplots(figsize=(6, 3.5))
    for run in runs:
        ax.plot(run["t"], run["vx_mean"], label=run["name"])
    ax.set(xlabel="t / tau", ylabel="mean vx / sqrt(gd)", title="approach to steady state")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(f"{out}/chute_transient{tag}.png", dpi=90)

    # The paper's Fig. 5: Omega(h/2) against gdot(h/2) tau_l (tau_l in tau),
    # one point per run, where it finds one curve for every kn and angle;
    # against gdot(h/2) <tau_c> it finds none. (Within one run Omega(z) =
    # beta / (kappa gdot(z)) falls as 1/gdot by construction, so the slabs
    # of a run say nothing about a collapse; only runs do.)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for run in runs:
        r, c = run["rheology"], run["contacts"]
        if not r.get("fit_ok", 0):
            continue
        # The fit's standard errors of beta and kappa, propagated (as
        # independent) into Omega = beta / (kappa gdot).
        om = r["omega_mid"]
        err = np.hypot(r["beta_err"] / (r["kappa"] * r["shear_rate_mid"]), om * r["kappa_err"] / r["kappa"])
        for ax, t in zip(axes, (c["tau_l_star"], c["mean_tau_star"])):
            ax.errorbar([r["shear_rate_mid"] * t * run["t_col"]], [om], yerr=[err], fmt="o", ms=7, capsize=3,
                        label=run["name"])
    for ax in axes:
        # Linear through 0 (a stiff chute's Omega may fit slightly negative), logarithmic above 0.1.
        ax.set_xscale("log")
        ax.set_yscale("symlog", linthresh=0.1)
    axes[0].set(xlabel="gdot(h/2) tau_l", ylabel="Omega(h/2)", title="Omega(h/2) against gdot(h/2) tau_l, per run")
    axes[1].set(xlabel="gdot(h/2) <tau_c>", ylabel="Omega(h/2)", title="Omega(h/2) against gdot(h/2) <tau_c>, per run")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(f"{out}/chute_omega{tag}.png", dpi=90)


if __name__ == "__main__":
    main()
