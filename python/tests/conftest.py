"""Fixtures: the real `chute` and `chuted` binaries (CHUTE_BIN, CHUTED_BIN,
set by ctest; else build/ of this tree) and small real runs made by
`chute run` once per session."""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _binary(var: str, default: str) -> Path:
    p = Path(os.environ.get(var) or ROOT / default)
    if not p.is_file():
        pytest.exit(f"{p} not found: build it (cmake --build build) or set {var}", returncode=2)
    return p


@pytest.fixture(scope="session")
def chute_bin() -> Path:
    return _binary("CHUTE_BIN", "build/client/chute")


@pytest.fixture(scope="session")
def chuted_bin() -> Path:
    return _binary("CHUTED_BIN", "build/server/chuted")


def tiny_spec(kn: float, seed: int, name: str | None = None) -> dict:
    """About five seconds on one core: 600 spheres, h about 9 d, 20 tau + 20 tau,
    dt t_col/50 (the automatic dt is capped at 1e-4, which soft runs do not need)."""
    t_col = 4.9714046737217394e-3 * (2e5 / kn) ** 0.5
    return {
        "name": name or f"tiny kn={kn:g} seed={seed}",
        "geometry": {"base_length_d": 8, "base_width_d": 8, "flowing_particles": 600, "seed": seed},
        "contact": {"kn_mg_per_d": kn, "restitution": 0.88},
        "angle_deg": 24,
        "run": {"equilibrate_tau": 20, "sample_tau": 20, "dt_tau": round(t_col / 50, 6)},
    }


def run_chute(chute_bin: Path, spec: dict, out: Path) -> Path:
    spec_file = out.parent / f"{out.name}.json"
    spec_file.write_text(json.dumps(spec))
    r = subprocess.run([str(chute_bin), "run", str(spec_file), "--out", str(out)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="session")
def study(chute_bin, tmp_path_factory) -> Path:
    """Four real runs: kn 2e3 and 2e4, two seeds each, under study/<name>/."""
    root = tmp_path_factory.mktemp("study")
    for kn in (2e3, 2e4):
        for seed in (1, 2):
            run_chute(chute_bin, tiny_spec(kn, seed), root / f"kn{kn:g}-seed{seed}")
    return root
