"""The report's figures, in the notation of Silbert et al.

Each figure function takes the study's points (chute.study.Point) and
returns a matplotlib Figure, or raises CannotMake saying why the inputs
cannot make it. Error bars: between replicas, and for Omega(h/2) also the
sampling stretches' own error (omega_mid_block_err), see Point.mean_err.
"""
from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .study import Point  # noqa: E402

TAU_C = r"$\tau_c^*$"
P_TAU_C = r"$P(\tau_c^*)$"
MEAN_TAU_C = r"$\langle\tau_c^*\rangle$"
KN = r"$k_n$ [$mg/d$]"
Z = r"$z/d$"
OMEGA_MID = r"$\Omega(h/2)$"


class CannotMake(Exception):
    """The inputs cannot make this figure; the message says why."""


def _new(ncols=1, width=5.0, height=4.0):
    fig, axes = plt.subplots(1, ncols, figsize=(width * ncols, height), layout="constrained")
    return fig, (np.atleast_1d(axes) if ncols > 1 else axes)


def _log_err(m, e):
    """Error bars for a log axis: a lower bar that would reach zero or below
    stops just above zero (the value is consistent with zero)."""
    m, e = np.asarray(m, float), np.asarray(e, float)
    return np.array([np.minimum(e, np.abs(m) * 0.999), e])


def _log_limits(ax, values, axis="y"):
    v = np.asarray(values, float)
    v = v[np.isfinite(v) & (v > 0)]
    if len(v):
        (ax.set_ylim if axis == "y" else ax.set_xlim)(v.min() / 3, v.max() * 3)


def _replicas(p: Point) -> str:
    return f" ({len(p.runs)} seeds)" if len(p.runs) > 1 else ""


def _mean_density(p: Point, edges_name: str, density_name: str):
    edges = p.runs[0].contacts.data[edges_name]
    rows = [r.contacts.data[density_name] for r in p.runs if np.array_equal(r.contacts.data[edges_name], edges)]
    rows = np.array(rows)
    mean = rows.mean(axis=0)
    err = rows.std(axis=0, ddof=1) / math.sqrt(len(rows)) if len(rows) >= 2 else np.zeros_like(mean)
    return edges, mean, err


def _kn_points(points: list[Point], what: str) -> list[Point]:
    kns = {p.kn for p in points}
    if len(kns) < 2:
        raise CannotMake(f"{what} needs runs at two or more kn (these have only kn = {', '.join(f'{k:g}' for k in sorted(kns))})")
    return sorted(points, key=lambda p: p.kn)


def _series_by_other(points: list[Point]) -> dict[str, list[Point]]:
    """Points split by everything that varies apart from kn (angle, law, ...), each sorted by kn."""
    out: dict[str, list[Point]] = {}
    for p in points:
        rest = ", ".join(part for part in p.label.split(", ") if not part.startswith("kn="))
        out.setdefault(rest, []).append(p)
    for v in out.values():
        v.sort(key=lambda p: p.kn)
    return out


def fig1_lifetimes(points: list[Point]):
    """Fig. 1: P(tau_c*) over the bulk, log-log and linear."""
    fig, (ax_log, ax_lin) = _new(2)
    lows = []
    for p in sorted(points, key=lambda p: p.kn):
        edges, mean, err = _mean_density(p, "tau_star_log_edges", "tau_star_log_density")
        centres = np.sqrt(edges[:-1] * edges[1:])
        ok = mean > 0
        line = ax_log.errorbar(centres[ok], mean[ok], yerr=_log_err(mean[ok], err[ok]), fmt=".-", ms=3, capsize=1.5,
                               label=p.label + _replicas(p))
        lows.append(mean[ok])
        edges, mean, err = _mean_density(p, "tau_star_edges", "tau_star_density")
        centres = 0.5 * (edges[:-1] + edges[1:])
        keep = centres <= 10
        ax_lin.plot(centres[keep], mean[keep], color=line[0].get_color(), lw=1)
        ax_lin.fill_between(centres[keep], (mean - err)[keep], (mean + err)[keep], color=line[0].get_color(), alpha=0.3, lw=0)
    ax_log.set(xscale="log", yscale="log", xlabel=TAU_C, ylabel=P_TAU_C, title=r"$P(\tau_c^*)$, bulk, log-log")
    _log_limits(ax_log, np.concatenate(lows))
    ax_lin.set(xlabel=TAU_C, ylabel=P_TAU_C, title=r"$P(\tau_c^*)$, linear bins, $\tau_c^* \leq 10$")
    ax_log.legend(fontsize=7)
    return fig


def fig2_depth_profiles(points: list[Point]):
    """Fig. 2: <tau_c*>(z) and 1/gdot*(z)."""
    fig, (a, b) = _new(2)
    for p in sorted(points, key=lambda p: p.kn):
        z, m, e = p.profile("profiles", "z", "tau_c_mean_star")
        ok = np.isfinite(m) & (m > 0)
        line = a.errorbar(z[ok], m[ok], yerr=_log_err(m[ok], e[ok]), fmt=".-", ms=3, capsize=1.5, label=p.label + _replicas(p))
        z, m, e = p.profile("profiles", "z", "inv_shear_time_star")
        ok = np.isfinite(m) & (m > 0)
        b.errorbar(z[ok], m[ok], yerr=_log_err(m[ok], e[ok]), fmt=".-", ms=3, capsize=1.5, color=line[0].get_color())
    a.set(xlabel=Z, ylabel=MEAN_TAU_C + r"$(z)$", yscale="log", title=r"mean contact lifetime of contacts born at $z$")
    b.set(xlabel=Z, ylabel=r"$1/\dot\gamma^*(z)$", yscale="log", title=r"shear time $1/(\dot\gamma\, t_{col})$")
    a.legend(fontsize=7)
    return fig


def fig3_lifetimes_against_kn(points: list[Point]):
    """Fig. 3: <tau_c*>, tau*_max and n_c against kn."""
    pts = _kn_points(points, "Fig. 3")
    fig, axes = _new(3, width=4.2)
    for rest, series in _series_by_other(pts).items():
        kn = [p.kn for p in series]
        for ax, name in zip(axes, ("mean_tau_star", "max_tau_star", "n_c")):
            m, e = zip(*(p.mean_err("contacts", name) for p in series))
            ax.errorbar(kn, m, yerr=e, fmt="o-", ms=4, capsize=2, label=rest or None)
    for ax, ylabel in zip(axes, (MEAN_TAU_C, r"$\tau^*_{max}$", r"$n_c$")):
        ax.set(xscale="log", xlabel=KN, ylabel=ylabel)
    axes[0].set_yscale("log")
    axes[1].set_yscale("log")
    if any(ax.get_legend_handles_labels()[1] for ax in axes[:1]):
        axes[0].legend(fontsize=7)
    return fig


def _fitted(points: list[Point]) -> list[Point]:
    return [p for p in points if any(r.rheology.attrs.get("fit_ok") for r in p.runs)]


def fig4_omega_against_kn(points: list[Point]):
    """Fig. 4: Omega(h/2) against kn, Omega(z) inset."""
    pts = [p for p in _kn_points(points, "Fig. 4") if p in _fitted(points)]
    if len({p.kn for p in pts}) < 2:
        raise CannotMake("Fig. 4 needs a rheology fit (fit_ok = 1) at two or more kn")
    fig, ax = _new(1, width=6, height=4.5)
    all_m = []
    # Omega(h/2) of a short run can come out negative (beta < 0); then the
    # axis is linear, so that no point is hidden.
    positive = all(_omega(p)[0] > 0 for p in pts)
    for rest, series in _series_by_other(pts).items():
        m, e = zip(*(_omega(p) for p in series))
        all_m += m
        ax.errorbar([p.kn for p in series], m, yerr=_log_err(m, e) if positive else e, fmt="o-", ms=4, capsize=2,
                    label=rest or None)
    ax.set(xscale="log", yscale="log" if positive else "linear", xlabel=KN, ylabel=OMEGA_MID)
    if positive:
        _log_limits(ax, all_m)
    if ax.get_legend_handles_labels()[1]:
        ax.legend(fontsize=7, loc="lower left")
    # The points keep to the lower 55% of the axes, so that the inset above
    # them hides none (a stiff point with a large Omega sat under it).
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, lo * (hi / lo) ** (1 / 0.55) if positive else lo + (hi - lo) / 0.55)
    inset = ax.inset_axes([0.58, 0.6, 0.38, 0.36])
    for p in pts:
        z, m, _ = p.profile("profiles", "z", "omega")
        ok = np.isfinite(m) & (m > 0)
        inset.plot(z[ok], m[ok], lw=1, label=p.label)
    inset.set(yscale="log", xlabel=Z, ylabel=r"$\Omega(z)$")
    inset.legend(fontsize=5, loc="upper left")
    inset.tick_params(labelsize=6)
    inset.xaxis.label.set_size(7)
    inset.yaxis.label.set_size(7)
    return fig


def _omega(p: Point) -> tuple[float, float]:
    ok = [r for r in p.runs if r.rheology.attrs.get("fit_ok")]
    sub = Point(ok, p.label)
    return sub.mean_err("rheology", "omega_mid", within="omega_mid_block_err")


def fig5_omega_collapse(points: list[Point]):
    """Fig. 5: Omega(h/2) against gdot tau_l and against gdot <tau_c>."""
    pts = _fitted(points)
    if len(pts) < 2:
        raise CannotMake(f"Fig. 5 needs a rheology fit (fit_ok = 1) at two or more points ({len(pts)} have one)")
    fig, (a, b) = _new(2)
    all_m = []
    positive = all(_omega(p)[0] > 0 for p in pts)
    for p in sorted(pts, key=lambda p: p.kn):
        ok = [r for r in p.runs if r.rheology.attrs.get("fit_ok")]
        sub = Point(ok, p.label)
        om, om_e = _omega(p)
        x1, x1_e = sub.mean_err("rheology", "gdot_tau_l_mid")
        # gdot(h/2) <tau_c> with <tau_c> in tau (mean_tau_star is in t_col).
        x2v = np.array([r.rheology.attrs["shear_rate_mid"] * r.contacts.attrs["mean_tau_star"] * r.attrs["t_col"] for r in ok])
        x2 = float(np.mean(x2v))
        x2_e = float(np.std(x2v, ddof=1) / math.sqrt(len(x2v))) if len(x2v) >= 2 else 0.0
        yerr = _log_err([om], [om_e]) if positive else [om_e]
        line = a.errorbar(x1, om, xerr=x1_e, yerr=yerr, fmt="o", ms=5, capsize=2, label=p.label + _replicas(sub))
        b.errorbar(x2, om, xerr=x2_e, yerr=yerr, fmt="o", ms=5, capsize=2, color=line[0].get_color())
        all_m.append(om)
    yscale = "log" if positive else "linear"
    a.set(xscale="log", yscale=yscale, xlabel=r"$\dot\gamma\,\tau_l$", ylabel=OMEGA_MID)
    b.set(xscale="log", yscale=yscale, xlabel=r"$\dot\gamma\,\langle\tau_c\rangle$", ylabel=OMEGA_MID)
    if positive:
        _log_limits(a, all_m)
        _log_limits(b, all_m)
    a.legend(fontsize=7)
    return fig


def bagnold_curve(r) -> tuple[np.ndarray, np.ndarray]:
    """The fitted law's vx(z) over the fitted slabs, as core/rheology.cc
    integrates it: v0 at the lowest fitted slab plus the trapezoid integral
    of gdot(sigma_xz(z)) from sigma = kappa gdot^2 + beta gdot."""
    rh, pr = r.rheology.attrs, r.profiles.data
    z, s = pr["z"], pr["sigma_xz"]
    keep = (z >= rh["fit_z_lo"]) & (z <= rh["fit_z_hi"]) & (s > 0)
    z, s = z[keep], s[keep]
    k, b = rh["kappa"], rh["beta"]
    disc = np.sqrt(b * b + 4 * k * s)
    g = 2 * s / (b + disc) if b >= 0 else (disc - b) / (2 * k)
    v = rh["v0"] + np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(z))])
    return z, v


def profiles_phi_vx(points: list[Point]):
    """phi(z) and vx(z), with the fitted Bagnold law of each run."""
    fig, (a, b) = _new(2)
    fit_label = r"fit $\sigma=\kappa\dot\gamma^2+\beta\dot\gamma$"
    for p in sorted(points, key=lambda p: p.kn):
        z, m, e = p.profile("profiles", "z", "phi")
        line = a.errorbar(z, m, yerr=e, fmt=".-", ms=3, capsize=1.5, label=p.label + _replicas(p))
        c = line[0].get_color()
        z, m, e = p.profile("profiles", "z", "vx")
        b.errorbar(z, m, yerr=e, fmt=".", ms=3, capsize=1.5, color=c)
        for i, r in enumerate(p.runs):
            if r.rheology.attrs.get("fit_ok"):
                zf, vf = bagnold_curve(r)
                b.plot(zf, vf, "-", color=c, lw=0.8, label=fit_label)
                fit_label = None
    a.set(xlabel=Z, ylabel=r"$\phi(z)$", title="volume fraction")
    b.set(xlabel=Z, ylabel=r"$v_x(z)/\sqrt{gd}$", title="flow velocity (points) and fitted law (lines)")
    a.legend(fontsize=7)
    if fit_label is None:
        b.legend(fontsize=7)
    return fig


def stress_against_weight(points: list[Point]):
    """Measured s_zz and -s_zx against the weight above (sigma_zz, sigma_xz)."""
    fig, (a, b) = _new(2)
    for p in sorted(points, key=lambda p: p.kn):
        for i, (comp, sign, weight, ax) in enumerate((("zz", 1, "sigma_zz", a), ("zx", -1, "sigma_xz", b))):
            zs = {}
            for r in p.runs:
                for z, m, w in zip(r.profiles.z, sign * r.stress(comp), r.profiles.data[weight]):
                    zs.setdefault(round(float(z), 6), []).append((w, m))
            rows = [np.array(zs[k]) for k in sorted(zs)]
            w = np.array([x[:, 0].mean() for x in rows])
            m = np.array([x[:, 1].mean() for x in rows])
            ax.plot(w, m, ".", ms=4, label=p.label + _replicas(p) if i == 0 else None)
    for ax, meas, weight in ((a, r"$s_{zz}$", r"$\sigma_{zz}$"), (b, r"$-s_{zx}$", r"$\sigma_{xz}$")):
        lo, hi = ax.get_xlim()
        ax.plot([0, hi], [0, hi], "k--", lw=0.8, label="momentum balance" if ax is a else None)
        ax.set(xlabel=weight + r" (weight above) [$mg/d^2$]", ylabel=meas + r" measured [$mg/d^2$]")
    a.legend(fontsize=7)
    return fig


def steady_state(points: list[Point]):
    """The approach to steady state: kinetic energy and mean velocity against time."""
    fig, (a, b) = _new(2)
    for p in sorted(points, key=lambda p: p.kn):
        color = None
        for i, r in enumerate(p.runs):
            ts = r.timeseries.data
            line, = a.plot(ts["t"], ts["ke_per_particle"], lw=0.8, color=color, label=p.label if i == 0 else None)
            color = line.get_color()
            b.plot(ts["t"], ts["vx_mean"], lw=0.8, color=color)
            t_eq = r.attrs["steps_equilibrate"] * r.attrs["dt"]
            for ax in (a, b):
                ax.axvline(t_eq, color=color, lw=0.5, ls=":")
    a.set(xlabel=r"$t/\tau$", ylabel=r"$E_{kin}$ per sphere [$mgd$]", yscale="log",
          title="approach to steady state (dotted: sampling starts)")
    b.set(xlabel=r"$t/\tau$", ylabel=r"$\langle v_x\rangle/\sqrt{gd}$")
    a.legend(fontsize=7)
    return fig


# The report's figures in order: file stem, title, function.
FIGURES = (
    ("fig1_lifetime_distribution", "Fig. 1: P(τc*) per kn, log–log and linear", fig1_lifetimes),
    ("fig2_depth_profiles", "Fig. 2: depth profiles of ⟨τc*⟩(z) and 1/γ̇*(z)", fig2_depth_profiles),
    ("fig3_lifetimes_against_kn", "Fig. 3: ⟨τc*⟩, τ*max and n_c against kn", fig3_lifetimes_against_kn),
    ("fig4_omega_against_kn", "Fig. 4: Ω(h/2) against kn, Ω(z) inset", fig4_omega_against_kn),
    ("fig5_omega_collapse", "Fig. 5: Ω(h/2) against γ̇τl and γ̇⟨τc⟩", fig5_omega_collapse),
    ("profiles_phi_vx", "Profiles of φ and vx with the fitted Bagnold law", profiles_phi_vx),
    ("stress_against_weight", "Measured stress against the weight above", stress_against_weight),
    ("steady_state", "Approach to steady state", steady_state),
)
