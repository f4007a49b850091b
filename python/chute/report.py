"""chute report DIR... --out REPORT: the paper's figures, summary.csv and
index.html from any mix of result directories.

Each DIR is searched recursively for results.h5 (a job directory with a
spec.json but no results.h5 is reported as missing). Replicas (the same
filled spec apart from geometry.seed and name) are averaged into one point,
with error bars from their spread and, for Omega(h/2), from the sampling
stretches (omega_mid_block_err). A figure the inputs cannot make is skipped
with one line on stderr saying why; a result directory that cannot be read
is reported by name and the rest are still reported.

Exit status: 0 every result directory was read and the report written;
1 the report was written but some result directory could not be read, or
none could be read (nothing written), or writing failed; 2 bad command line.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import figures as figs
from . import html_index, summary
from .results import ResultsError, find, load
from .study import group_points

PROG = "chute report"


def say(text: str) -> None:
    print(f"{PROG}: {text}", file=sys.stderr, flush=True)


def parse_args(argv):
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                epilog="Exit status: 0 all read; 1 some result directory not read, "
                                       "or nothing to report; 2 bad command line.")
    p.add_argument("dirs", nargs="+", metavar="DIR", help="result directories, or directories holding them")
    p.add_argument("--out", required=True, metavar="REPORT", help="directory to write the report into (created)")
    p.add_argument("--title", default="chute report", help="title of index.html")
    return p.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    problems: list[str] = []

    def problem(e: ResultsError):
        problems.append(str(e))
        say(f"error: {e}")

    dirs = find(args.dirs, on_error=problem)
    say(f"reading {len(dirs)} result director{'y' if len(dirs) == 1 else 'ies'}")
    runs = []
    for d in dirs:
        try:
            runs.append(load(d))
        except ResultsError as e:
            problem(e)
    if not runs:
        say("error: no readable results.h5 under " + ", ".join(args.dirs) + "; nothing written")
        return 1
    points = group_points(runs)
    say(f"{len(runs)} runs, {len(points)} point{'' if len(points) == 1 else 's'} "
        f"({sum(len(p.runs) > 1 for p in points)} with replicas)")

    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        say(f"error: --out {out}: {e.strerror}")
        return 1
    made, skipped = [], []
    for stem, title, make in figs.FIGURES:
        try:
            fig = make(points)
        except figs.CannotMake as e:
            skipped.append((title, str(e)))
            say(f"skipped {stem}: {e}")
            continue
        fig.suptitle(title, fontsize=10)
        try:
            for ext in ("png", "svg"):
                fig.savefig(out / f"{stem}.{ext}", dpi=130)
        except OSError as e:
            say(f"error: {out / stem}: {e.strerror}")
            return 1
        finally:
            figs.plt.close(fig)
        made.append((stem, title))
        say(f"wrote {out / stem}.png, .svg")

    header, body = summary.rows(points)
    try:
        summary.write(out / "summary.csv", header, body)
        (out / "index.html").write_text(
            html_index.page(args.title, made, skipped, problems, header, body, args.dirs), encoding="utf-8")
    except OSError as e:
        say(f"error: {out}: {e.strerror}")
        return 1
    say(f"wrote {out / 'summary.csv'} ({len(body)} rows) and {out / 'index.html'}")
    if problems:
        say(f"{len(problems)} result director{'y' if len(problems) == 1 else 'ies'} not read (listed above)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
