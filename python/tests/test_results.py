"""chute.results.load reads every dataset and attribute README.md documents,
exactly as h5py reads them, with their units."""
from __future__ import annotations

import json
import math
import shutil

import h5py
import numpy as np
import pytest

import chute
from chute.results import ATTRIBUTE_UNITS, DOCUMENTED_DATASETS, ResultsError

# README.md, "Results": the attributes of each group.
DOCUMENTED_ATTRIBUTES = {
    "/": ["chute_version", "spec_json", "t_col", "dt", "gamma_n", "steps_equilibrate", "steps_sample",
          "interrupted", "steady_reached", "steady_time", "sample_ke_change", "sample_vx_mean_change",
          "base_particles", "wall_seconds", "particle_steps_per_second", "observer_seconds", "stepping_seconds"],
    "profiles": ["slab_thickness", "samples"],
    "contacts": ["mean_tau_star", "max_tau_star", "tau_l_star", "count", "n_c", "censored", "censored_base",
                 "base_count", "base_mean_tau_star", "bulk_z_lo", "bulk_z_hi"],
    "rheology": ["kappa", "kappa_err", "beta", "beta_err", "v0", "residual_rms", "fit_z_lo", "fit_z_hi", "fit_ok",
                 "h", "omega_mid", "shear_rate_mid", "gdot_tau_l_mid", "omega_mid_block_err"],
}


def same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def one_run(study):
    return sorted(p for p in study.iterdir() if p.is_dir())[0]


def test_every_documented_dataset_and_attribute(study):
    d = one_run(study)
    r = chute.load(d)
    with h5py.File(d / "results.h5") as f:
        for group, names in DOCUMENTED_DATASETS.items():
            g = r.group(group)
            for name in names:
                np.testing.assert_array_equal(g[name], f[group][name][()], err_msg=f"/{group}/{name}")
                assert getattr(g, name) is g[name]
                assert g[name].dtype == np.float64
                assert g.units[name] == f[group][name].attrs["units"]
                assert g.units[name], f"/{group}/{name} has no units"
        for group, names in DOCUMENTED_ATTRIBUTES.items():
            attrs = r.attrs if group == "/" else r.group(group).attrs
            units = r.units if group == "/" else r.group(group).units
            h5 = f.attrs if group == "/" else f[group].attrs
            for name in names:
                expected = h5[name]
                expected = expected.decode() if isinstance(expected, bytes) else (
                    expected.item() if hasattr(expected, "item") else expected)
                assert same(attrs[name], expected), f"{group} {name}: {attrs[name]!r} != {expected!r}"
                assert name in units and units[name] == ATTRIBUTE_UNITS[group][name]
            # and nothing in the file the loader did not take
            assert set(h5) <= set(attrs)
    assert r.units["t_col"] == "tau" and r.rheology.units["h"] == "d" and r.profiles.units["z"] == "d"
    assert r.stress("zz").shape == r.profiles.z.shape
    np.testing.assert_array_equal(r.stress("zx"), r.profiles.stress_measured[:, 6])
    assert r.spec == json.loads((d / "spec.json").read_text())
    assert r.spec["contact"]["kn_mg_per_d"] in (2000, 20000)


def test_missing_results_names_the_file(study, tmp_path):
    d = tmp_path / "job"
    d.mkdir()
    shutil.copy(one_run(study) / "spec.json", d)
    with pytest.raises(ResultsError) as e:
        chute.load(d)
    assert str(d / "results.h5") in str(e.value) and "missing" in str(e.value)


@pytest.mark.parametrize("damage", ["garbage", "truncated"])
def test_corrupt_results_names_the_file(study, tmp_path, damage):
    d = tmp_path / "job"
    shutil.copytree(one_run(study), d)
    h5 = d / "results.h5"
    if damage == "garbage":
        h5.write_bytes(b"not an HDF5 file\n" * 100)
    else:
        h5.write_bytes(h5.read_bytes()[: h5.stat().st_size // 3])
    with pytest.raises(ResultsError) as e:
        chute.load(d)
    assert str(h5) in str(e.value)


def test_spec_from_results_file_when_spec_json_is_absent(study, tmp_path):
    d = tmp_path / "job"
    shutil.copytree(one_run(study), d)
    (d / "spec.json").unlink()
    r = chute.load(d)
    assert r.spec == json.loads((one_run(study) / "spec.json").read_text())
