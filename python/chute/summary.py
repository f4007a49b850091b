"""summary.csv: one row per result directory.

Columns: dir, point (replicas share it), name, every spec field that varies
between the runs, every /contacts and /rheology attribute, and the root's
steady-state and drift attributes. A float is written as repr() of the
double, so that float(cell) gives back the attribute exactly.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from .results import Results
from .study import Point, flatten, varying_fields

STEADY_ATTRIBUTES = ("steady_reached", "steady_time", "sample_ke_change", "sample_vx_mean_change", "interrupted")


def cell(value: Any) -> str:
    if isinstance(value, float):
        return repr(value)  # round-trips, "nan" and "inf" included
    if value is None:
        return ""
    return str(value)


def columns(runs: list[Results]) -> tuple[list[str], list[str], list[str]]:
    spec_fields = varying_fields(runs)
    contacts = sorted(set().union(*(r.contacts.attrs for r in runs))) if runs else []
    rheology = sorted(set().union(*(r.rheology.attrs for r in runs))) if runs else []
    return spec_fields, contacts, rheology


def rows(points: list[Point], root: Path | None = None) -> tuple[list[str], list[list[str]]]:
    runs = [r for p in points for r in p.runs]
    spec_fields, contacts, rheology = columns(runs)
    header = (["dir", "point", "name"] + spec_fields + [f"contacts.{a}" for a in contacts]
              + [f"rheology.{a}" for a in rheology] + list(STEADY_ATTRIBUTES))
    out = []
    for i, p in enumerate(points, 1):
        for r in p.runs:
            flat = flatten(r.spec)
            out.append([str(r.path), str(i), r.spec.get("name", "")]
                       + [cell(flat.get(f)) for f in spec_fields]
                       + [cell(r.contacts.attrs.get(a)) for a in contacts]
                       + [cell(r.rheology.attrs.get(a)) for a in rheology]
                       + [cell(r.attrs.get(a)) for a in STEADY_ATTRIBUTES])
    return header, out


def write(path: Path, header: list[str], body: list[list[str]]) -> None:
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(body)


def parse_cell(text: str) -> float:
    """The inverse of cell() for numbers: float('nan') for 'nan'."""
    return float(text) if text else math.nan
