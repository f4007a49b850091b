"""`chute report` (the real binary, which runs python3 -m chute.report) on
small real runs: every figure as PNG and SVG, summary.csv equal to the
results.h5 attributes, replicas grouped, unreadable inputs reported by name,
figures the inputs cannot make skipped with a reason."""
from __future__ import annotations

import csv
import json
import math
import shutil
import subprocess
import xml.etree.ElementTree as ET

import h5py
import pytest

from chute.figures import FIGURES

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def report(chute_bin, *args):
    return subprocess.run([str(chute_bin), "report", *map(str, args)], capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def mixed(study, chute_bin, tmp_path_factory):
    """The study, one run whose spec name needs escaping, a corrupt
    results.h5 and a job directory without one."""
    root = tmp_path_factory.mktemp("mixed")
    shutil.copytree(study, root / "study")
    runs = sorted(p for p in (root / "study").iterdir() if p.is_dir())
    spec_file = runs[0] / "spec.json"
    spec = json.loads(spec_file.read_text())
    spec["name"] = '<script>alert("x")</script> & co'
    spec_file.write_text(json.dumps(spec))
    shutil.copytree(runs[1], root / "corrupt")
    (root / "corrupt" / "results.h5").write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 4000)
    (root / "unfinished").mkdir()
    shutil.copy(runs[1] / "spec.json", root / "unfinished")
    out = root / "report"
    r = report(chute_bin, root / "study", root / "corrupt", root / "unfinished", "--out", out)
    return root, out, r, runs


def test_every_figure_is_a_valid_png_and_svg(mixed):
    _, out, r, _ = mixed
    for stem, _, _ in FIGURES:
        png, svg = out / f"{stem}.png", out / f"{stem}.svg"
        assert png.read_bytes()[:8] == PNG_MAGIC, stem
        assert 10_000 < png.stat().st_size < 2_000_000, (stem, png.stat().st_size)
        root = ET.parse(svg).getroot()
        assert root.tag.endswith("svg"), stem
        assert svg.stat().st_size > 10_000
        assert f"wrote {out / stem}.png" in r.stderr


def test_unreadable_inputs_are_named_and_the_rest_reported(mixed):
    root, out, r, _ = mixed
    assert r.returncode == 1, r.stderr
    assert str(root / "corrupt" / "results.h5") in r.stderr
    assert str(root / "unfinished" / "results.h5") in r.stderr and "missing" in r.stderr
    html = (out / "index.html").read_text()
    assert str(root / "corrupt" / "results.h5") in html
    assert "4 runs, 2 points (2 with replicas)" in r.stderr


def test_summary_equals_the_attributes_exactly(mixed):
    _, out, _, runs = mixed
    with open(out / "summary.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4
    by_dir = {row["dir"]: row for row in rows}
    for d in runs:
        row = by_dir[str(d)]
        with h5py.File(d / "results.h5") as h:
            for group in ("contacts", "rheology"):
                assert h[group].attrs, group
                for name, value in h[group].attrs.items():
                    cell = float(row[f"{group}.{name}"])
                    assert cell == value or (math.isnan(cell) and math.isnan(value)), (d, group, name, cell, value)
            for name in ("steady_reached", "steady_time", "sample_ke_change", "sample_vx_mean_change"):
                cell, value = float(row[name]), h.attrs[name]
                assert cell == value or (math.isnan(cell) and math.isnan(value)), (name, cell, value)
        spec = json.loads((d / "spec.json").read_text())
        assert float(row["contact.kn_mg_per_d"]) == spec["contact"]["kn_mg_per_d"]
        assert int(row["geometry.seed"]) == spec["geometry"]["seed"]
    # the fields that are the same everywhere are not columns
    assert "angle_deg" not in rows[0] and "geometry.flowing_particles" not in rows[0]


def test_replicas_share_a_point(mixed):
    _, out, _, _ = mixed
    with open(out / "summary.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    points = {}
    for row in rows:
        points.setdefault(row["point"], set()).add((row["contact.kn_mg_per_d"], row["geometry.seed"]))
    assert sorted(len(v) for v in points.values()) == [2, 2]
    for seeds in points.values():
        assert len({kn for kn, _ in seeds}) == 1 and {s for _, s in seeds} == {"1", "2"}


def test_index_shows_everything_escaped(mixed):
    _, out, _, _ = mixed
    html = (out / "index.html").read_text()
    for stem, _, _ in FIGURES:
        assert f'src="{stem}.png"' in html and f'href="{stem}.svg"' in html
    assert "<script>" not in html
    assert "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt; &amp; co" in html
    assert 'href="summary.csv"' in html and "http" not in html.replace("https://", "")


def test_a_figure_the_inputs_cannot_make_is_skipped_with_a_reason(study, chute_bin, tmp_path):
    one_kn = [d for d in sorted(study.iterdir()) if d.is_dir() and d.name.startswith("kn2000-")]
    assert len(one_kn) == 2
    r = report(chute_bin, *one_kn, "--out", tmp_path / "report")
    assert r.returncode == 0, r.stderr
    lines = [line for line in r.stderr.splitlines() if line.startswith("chute report: skipped")]
    assert any("fig3_lifetimes_against_kn" in line and "two or more kn" in line for line in lines), r.stderr
    assert any("fig4_omega_against_kn" in line for line in lines), r.stderr
    assert not (tmp_path / "report" / "fig3_lifetimes_against_kn.png").exists()
    assert (tmp_path / "report" / "fig1_lifetime_distribution.png").exists()
    assert "two or more kn" in (tmp_path / "report" / "index.html").read_text()


def test_nothing_readable_and_bad_command_line(chute_bin, tmp_path):
    (tmp_path / "empty").mkdir()
    r = report(chute_bin, tmp_path / "empty", "--out", tmp_path / "report")
    assert r.returncode == 1 and "no readable results.h5" in r.stderr
    assert not (tmp_path / "report").exists()
    r = report(chute_bin, tmp_path / "empty")
    assert r.returncode == 2 and "--out" in r.stderr
