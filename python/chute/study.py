"""A study: result directories grouped into points, each point the replicas
of one spec (the same filled spec apart from geometry.seed and name)."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np

from .results import Results

# Spec fields that do not make a different point: a replica differs in its
# seed; the name is a label, and `derived` follows from the rest (its
# chute_version aside, which does not make a different point either).
REPLICA_FIELDS = ("geometry.seed", "name")
IGNORED_PREFIXES = ("derived.",)


def flatten(spec: dict, prefix: str = "") -> dict[str, Any]:
    """{"contact": {"kn_mg_per_d": 2e5}} -> {"contact.kn_mg_per_d": 2e5}."""
    out: dict[str, Any] = {}
    for key, value in spec.items():
        path = prefix + key
        if isinstance(value, dict):
            out.update(flatten(value, path + "."))
        else:
            out[path] = value
    return out


def _point_key(run: Results) -> str:
    fields = {k: v for k, v in flatten(run.spec).items()
              if k not in REPLICA_FIELDS and not k.startswith(IGNORED_PREFIXES)}
    return json.dumps(fields, sort_keys=True)


def varying_fields(runs: Iterable[Results]) -> list[str]:
    """Spec fields (dotted paths) whose value is not the same in every run, name and derived aside."""
    return varying_fields_of([flatten(r.spec) for r in runs])


@dataclass(eq=False)  # identity: points hold arrays
class Point:
    """The replicas of one spec."""

    runs: list[Results]
    label: str  # the varying fields that tell this point from the others

    @property
    def spec(self) -> dict:
        return self.runs[0].spec

    @property
    def kn(self) -> float:
        return float(self.spec["contact"]["kn_mg_per_d"])

    def attr(self, group: str, name: str) -> np.ndarray:
        return np.array([float(r.group(group).attrs[name]) for r in self.runs])

    def mean_err(self, group: str, name: str, within: str | None = None) -> tuple[float, float]:
        """Mean over the replicas and its error: the standard error between
        replicas (sample standard deviation / sqrt(n), n >= 2), added in
        quadrature to the mean of each replica's own error `within` (an
        attribute, such as omega_mid_block_err) / sqrt(n). NaN entries are
        left out; NaN where nothing is left."""
        v = self.attr(group, name)
        ok = np.isfinite(v)
        if not ok.any():
            return math.nan, math.nan
        v = v[ok]
        n = len(v)
        var = (np.var(v, ddof=1) / n) if n >= 2 else 0.0
        if within:
            w = self.attr(group, within)[ok]
            w = w[np.isfinite(w)]
            if len(w):
                var += float(np.mean(w ** 2)) / n
            elif n < 2:
                var = math.nan
        elif n < 2:
            var = 0.0
        return float(np.mean(v)), float(math.sqrt(var)) if not math.isnan(var) else math.nan

    def profile(self, group: str, zname: str, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A depth profile averaged over the replicas, slab by slab (slabs of
        the same centre; a slab some replicas lack averages those that have
        it): z, mean, standard error between replicas (0 with one)."""
        rows: dict[float, list[float]] = {}
        for r in self.runs:
            g = r.group(group)
            for z, v in zip(g.data[zname], g.data[name]):
                rows.setdefault(round(float(z), 6), []).append(float(v))
        z = np.array(sorted(rows))
        vals = [np.array(rows[k]) for k in z]
        mean = np.array([np.nanmean(v) if np.isfinite(v).any() else math.nan for v in vals])
        err = np.array([np.nanstd(v, ddof=1) / math.sqrt(np.isfinite(v).sum()) if np.isfinite(v).sum() >= 2 else 0.0
                        for v in vals])
        return z, mean, err


KN_FIELD = "contact.kn_mg_per_d"


def series_fields(points_specs: list[dict]) -> list[str]:
    """Of the fields that vary between points, kn and those that vary at a
    fixed kn: a field that only moves with kn (a dt chosen per kn, say)
    tells no two points of the same kn apart, so it would only lengthen
    legends."""
    flats = [flatten(s) for s in points_specs]
    fields = [f for f in varying_fields_of(flats) if f not in REPLICA_FIELDS]
    out = [f for f in fields if f == KN_FIELD]
    for f in fields:
        if f == KN_FIELD:
            continue
        by_kn: dict[str, set[str]] = {}
        for fl in flats:
            by_kn.setdefault(json.dumps(fl.get(KN_FIELD)), set()).add(json.dumps(fl.get(f), sort_keys=True))
        if any(len(v) > 1 for v in by_kn.values()):
            out.append(f)
    return out


def varying_fields_of(flats: list[dict]) -> list[str]:
    keys = sorted(set().union(*flats)) if flats else []
    return [k for k in keys if k != "name" and not k.startswith(IGNORED_PREFIXES)
            and len({json.dumps(f.get(k), sort_keys=True) for f in flats}) > 1]


def group_points(runs: list[Results]) -> list[Point]:
    """Replicas together, points in the order of their first run; each
    labelled by kn and the fields that vary at a fixed kn (series_fields)."""
    by_key: dict[str, list[Results]] = {}
    for r in runs:
        by_key.setdefault(_point_key(r), []).append(r)
    groups = list(by_key.values())
    fields = series_fields([g[0].spec for g in groups])
    points = []
    for g in groups:
        flat = flatten(g[0].spec)
        label = ", ".join(f"{short(f)}={format_value(flat.get(f))}" for f in fields) or (g[0].spec.get("name") or "run")
        points.append(Point(g, label))
    return points


SHORT_NAMES = {KN_FIELD: "kn", "angle_deg": "θ", "contact.model": "law"}


def short(field: str) -> str:
    """contact.kn_mg_per_d -> kn; others by their last part, enough for a legend."""
    return SHORT_NAMES.get(field, field.rsplit(".", 1)[-1])


def format_value(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)
