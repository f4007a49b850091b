"""Reading a results directory: DIR/spec.json and DIR/results.h5 (README.md, "Results").

    r = chute.results.load("results/small")
    r.profiles.z, r.profiles.units["z"]        # numpy array, "d"
    r.rheology["omega_mid"], r.rheology.units["omega_mid"]
    r.attrs["t_col"], r.units["t_col"]         # root attributes
    r.spec["contact"]["kn_mg_per_d"]

Datasets are float64 numpy arrays (their units from the file's own `units`
attribute); attributes are plain Python values (int, float, str), their
units from the README's table below (the file does not store them).
"""
from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np

RESULTS_FILE = "results.h5"
SPEC_FILE = "spec.json"

# Units of the attributes, as README.md's "Results" table gives them ("" for
# numbers without units and for flags and counts).
ATTRIBUTE_UNITS: dict[str, dict[str, str]] = {
    "/": {
        "chute_version": "", "spec_json": "", "t_col": "tau", "dt": "tau", "gamma_n": "1/tau",
        "steps_equilibrate": "steps", "steps_sample": "steps", "interrupted": "", "steady_reached": "",
        "steady_time": "tau", "sample_ke_change": "", "sample_vx_mean_change": "",
        "base_particles": "spheres", "wall_seconds": "s", "particle_steps_per_second": "1/s",
        "observer_seconds": "s", "stepping_seconds": "s",
    },
    "timeseries": {},
    "profiles": {"slab_thickness": "d", "samples": "samples"},
    "contacts": {
        "mean_tau_star": "t_col", "max_tau_star": "t_col", "tau_l_star": "t_col", "count": "contacts",
        "n_c": "contacts per flowing sphere", "censored": "contacts", "censored_base": "contacts",
        "base_count": "contacts", "base_mean_tau_star": "t_col", "bulk_z_lo": "d", "bulk_z_hi": "d",
    },
    "rheology": {
        "kappa": "tau^2 m g / d^2", "kappa_err": "tau^2 m g / d^2", "beta": "tau m g / d^2",
        "beta_err": "tau m g / d^2", "v0": "sqrt(g d)", "residual_rms": "sqrt(g d)", "fit_z_lo": "d",
        "fit_z_hi": "d", "fit_ok": "", "h": "d", "omega_mid": "", "shear_rate_mid": "1/tau",
        "gdot_tau_l_mid": "", "omega_mid_block_err": "",
    },
}

# What the README documents, so that a file missing one of them is reported
# as incomplete rather than met later as a KeyError.
DOCUMENTED_DATASETS: dict[str, tuple[str, ...]] = {
    "timeseries": ("t", "ke_per_particle", "vx_mean", "n_c"),
    "profiles": ("z", "phi", "vx", "shear_rate", "inv_shear_time_star", "granular_temperature", "n_c",
                 "tau_c_mean_star", "sigma_xz", "sigma_zz", "stress_measured", "omega"),
    "contacts": ("tau_star_edges", "tau_star_density", "tau_star_log_edges", "tau_star_log_density",
                 "slab_z", "slab_tau_star_density", "slab_tau_star_log_density", "slab_count",
                 "slab_mean_tau_star"),
    "rheology": ("omega_mid_blocks",),
}

# Columns of /profiles/stress_measured.
STRESS_COLUMNS = ("xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz")


class ResultsError(Exception):
    """A results directory that cannot be read; the message names the file."""

    def __init__(self, path: os.PathLike | str, why: str):
        self.path = str(path)
        super().__init__(f"{self.path}: {why}")


def _plain(value: Any) -> Any:
    """An HDF5 attribute as a plain Python value, exactly (float64 stays the same double)."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray):
        return value.tolist() if value.ndim else value.item()
    if isinstance(value, np.generic):
        return value.item()
    return value


@dataclass(frozen=True)
class Group(Mapping):
    """One group of results.h5: its datasets (numpy arrays) and attributes (plain values).

    g["name"] and g.name look in both; g.units["name"] is the unit text of either.
    """

    name: str
    data: dict[str, np.ndarray] = field(default_factory=dict)
    attrs: dict[str, Any] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)

    def __getitem__(self, key: str) -> Any:
        if key in self.data:
            return self.data[key]
        if key in self.attrs:
            return self.attrs[key]
        raise KeyError(f"/{self.name} has no dataset or attribute '{key}'")

    def __iter__(self) -> Iterator[str]:
        yield from self.data
        yield from self.attrs

    def __len__(self) -> int:
        return len(self.data) + len(self.attrs)

    def __getattr__(self, key: str) -> Any:
        if key.startswith("_") or key in ("name", "data", "attrs", "units"):
            raise AttributeError(key)
        try:
            return self[key]
        except KeyError as e:
            raise AttributeError(str(e)) from None


@dataclass(frozen=True, eq=False)  # identity: it holds arrays
class Results:
    """A results directory, read whole into memory."""

    path: Path  # the directory
    spec: dict  # spec.json (the spec as run, defaults and derived filled in)
    attrs: dict[str, Any]  # root attributes of results.h5
    units: dict[str, str]  # their units
    timeseries: Group
    profiles: Group
    contacts: Group
    rheology: Group

    @property
    def name(self) -> str:
        return self.spec.get("name", "") or self.path.name

    def group(self, name: str) -> Group:
        return {"timeseries": self.timeseries, "profiles": self.profiles, "contacts": self.contacts,
                "rheology": self.rheology}[name]

    def stress(self, component: str) -> np.ndarray:
        """One column of /profiles/stress_measured ("xx" ... "zz")."""
        return self.profiles.stress_measured[:, STRESS_COLUMNS.index(component)]


def _read_group(f, name: str, h5file: Path) -> Group:
    if name not in f:
        raise ResultsError(h5file, f"no group /{name} (not a chute results file, or an older layout)")
    g = f[name]
    data, units = {}, {}
    for key in DOCUMENTED_DATASETS[name]:
        if key not in g:
            raise ResultsError(h5file, f"no dataset /{name}/{key}")
    for key, ds in g.items():
        data[key] = np.array(ds[()], dtype=np.float64)
        units[key] = _plain(ds.attrs.get("units", ""))
    attrs = {k: _plain(v) for k, v in g.attrs.items()}
    for k in attrs:
        units[k] = ATTRIBUTE_UNITS[name].get(k, "")
    return Group(name, data, attrs, units)


def load(directory: os.PathLike | str) -> Results:
    """Reads DIR/results.h5 and DIR/spec.json (else the spec_json kept in results.h5).

    Raises ResultsError naming the file when results.h5 is missing, is not
    HDF5, is cut short, or lacks a documented dataset, or spec.json is not JSON.
    """
    import h5py  # here, so that `import chute` works without h5py for the client alone

    d = Path(directory)
    h5file = d / RESULTS_FILE
    if not d.is_dir():
        raise ResultsError(d, "no such directory")
    if not h5file.is_file():
        raise ResultsError(h5file, "missing (the run has not finished, failed, or was not fetched in full)")
    try:
        with h5py.File(h5file, "r") as f:
            attrs = {k: _plain(v) for k, v in f.attrs.items()}
            groups = {n: _read_group(f, n, h5file) for n in DOCUMENTED_DATASETS}
    except ResultsError:
        raise
    except (OSError, KeyError, ValueError) as e:
        raise ResultsError(h5file, f"not a readable HDF5 results file ({e})") from None
    units = {k: ATTRIBUTE_UNITS["/"].get(k, "") for k in attrs}
    spec_file = d / SPEC_FILE
    try:
        if spec_file.is_file():
            spec = json.loads(spec_file.read_text(encoding="utf-8"))
        else:
            spec_file = h5file
            spec = json.loads(attrs.get("spec_json", "{}"))
    except (ValueError, UnicodeDecodeError) as e:
        raise ResultsError(spec_file, f"the spec is not valid JSON ({e})") from None
    return Results(d, spec, attrs, units, **groups)


def find(paths, on_error=None) -> list[Path]:
    """Result directories under each of `paths`: every directory holding a
    results.h5 (searched recursively), or a directory that is a job's but has
    none (spec.json, events.jsonl, checkpoint.h5 without results.h5), so
    that its absence is reported. Sorted, each once."""
    found: set[Path] = set()
    for p in map(Path, paths):
        if p.is_file() and p.name == RESULTS_FILE:
            found.add(p.parent)
            continue
        if not p.is_dir():
            if on_error:
                on_error(ResultsError(p, "no such directory"))
            continue
        for root, dirs, files in os.walk(p):
            dirs.sort()
            if RESULTS_FILE in files or SPEC_FILE in files:
                found.add(Path(root))
    return sorted(found)
