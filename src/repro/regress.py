"""Figure regression: compare freshly regenerated result tables with the committed ``results/``.

``python -m repro.regress NEW_DIR [REF_DIR]`` (``REF_DIR`` defaults to ``results/``)
compares every CSV of ``REF_DIR`` with the file of the same name in ``NEW_DIR`` and
exits non-zero, listing every difference, when any is out of tolerance.

Tolerance, cell by cell (rows in the order the notebooks write them):

* text cells (methods, primitives, rules, failure names) must be equal;
* shares and rates (columns named like a rate, or cells holding a fraction in [0, 1])
  within **2 points** (0.02), or one item of the row's sample where the table gives its
  size (one grasp trial in 30 moves a rate by 3.3 points); a rate's 95 % interval bounds
  within what the successes that tolerance allows move them (a Wilson bound moves
  further than the rate near 0 and 1: 9 of 10 trials give 0.596, 8 of 10 give 0.490);
* counts (columns or cells of whole numbers) within 2 or 2 % of the reference,
  whichever is more;
* measurements (sizes in metres, angles, pixels, centimetres: columns so named) within
  5 % or a unit floor (1 mm, 0.5 degree, 0.1 cm, 2 pixels), whichever is more;
* rows of CGAL's Efficient RANSAC within 5 points (counts 5 %), or 3 standard errors of
  the difference of two independent draws at the row's rate where that is more: its
  generator is seeded from the clock, so both tables are draws; the same for the
  out-of-distribution ablation rows (:data:`VARYING_ROWS`), which amplify any change of
  the trained network;
* the tables of networks meeting data unlike their training (chapter 8's everyday shapes,
  chapter 9's real recordings, chapter 2's contact scenes) and of grasp trials under
  pybullet physics (:data:`VARYING_FILES`) within 5 points, or 3 binomial standard
  errors of the share pooled over both runs at the row's sample size where that is more
  (4 for chapter 9's per-group tables and chapter 8's per-mesh table, :data:`GROUP_FILES`).

Why: on the machine type that made ``results/`` the regeneration is deterministic up to
CGAL's unseedable generator, while a CPU with other vector units (native bfloat16 or
not) trains slightly different networks; 2 points flags real drift without flagging a
CPU change where the networks meet data like their training. Where they do not, and
where a grasp trial's outcome hangs on them and on the physics, another CPU's networks
change the answers for a handful of items as a new draw would (up to 6 of 97 real
objects and 4 of 20 everyday grasps between two machine types on 2026-12-17): there
only a change beyond sampling noise counts. The measurements behind these choices are in the book's Reproducibility
page. Timing tables are not compared (:data:`SKIP_FILES`, :data:`SKIP_COLUMNS`), nor
per-trial listings whose aggregates are.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import pandas as pd

from . import paths

SKIP_FILES = {"benchmarks.csv", "run_times.csv", "grasp_trials.csv", "everyday_grasp_trials.csv",
              "everyday_grasp_trials_ours.csv"}
"""Timings (machine-dependent) and the per-trial listings (their aggregates are compared)."""
SKIP_COLUMNS = {"wall_time"}
UNIT_FLOORS = (("_deg", 0.5), ("_m", 0.001), ("(cm)", 0.1), ("pixels", 2.0))
"""Smallest difference that counts for a measurement, by the unit its column name ends in
(degrees, metres, centimetres, pixels); 0.001 otherwise."""
SIZE_COLUMNS = ("n", "trials", "objects", "segments")
"""A row's sample size, where the table has it: a rate may move by one item of it (one grasp
trial in 30 is 3.3 points), or by 2 points, whichever is more."""
UNSEEDED_ROWS = ("CGAL",)
"""Rows (or columns) whose name contains one of these come from CGAL's Efficient RANSAC,
whose random generator cannot be seeded from Python: compared as two independent draws
(:func:`_unseeded_tolerance`)."""
VARYING_ROWS = ("step 2 off", "noise off", "noise doubled", "(30 scenes)", "(N = 30)")
"""The ablation rows where the chapter-3 network meets segments unlike its training data
(step 2 off, noise off or doubled), and those of the small ablation networks (15 or 30
scenes, 3 epochs). They amplify any difference in the trained network, so a network
trained on another CPU shows there most: compared like CGAL's rows
(:func:`_unseeded_tolerance`). (The small networks' rows moved by 3 to 4
points between an AVX2 machine and one with native bfloat16 on 2026-12-21.)"""


VARYING_FILES = ("everyday_surfaces.csv", "everyday_objects.csv", "everyday_by_object.csv",
                 "object_split_contact.csv", "fig7_real.csv", "fig7_real_groups.csv", "fig8_real.csv",
                 "fig8_real_groups.csv", "fig11.csv", "grasp_settings.csv", "everyday_grasps.csv",
                 "everyday_grasps_ours.csv", "everyday_grasps_rounded.csv", "everyday_points_development.csv",
                 "real_step2_sweep.csv")
"""Tables that move like a new random draw when a CPU with other vector units trains
slightly different networks. Chapter 8's scoring tables: the networks meet shapes they
were never trained on. Chapter 9's real recordings are as far from the simulated training
scans, and its groups are small. Chapter 2's contact scenes settle under pybullet physics,
where another CPU's arithmetic may tip a stack the other way. The grasp tables of chapters
7 and 8: every trial's outcome hangs on the network's answer and on the physics. Compared
within 5 points, or 3 binomial standard errors of the reference share at the row's sample
size where that is more (:func:`_statistical_tolerance`)."""

GROUP_FILES = ("fig7_real_groups.csv", "fig8_real_groups.csv", "everyday_by_object.csv")
"""Tables of small subsets: chapter 9's rates per scene group (14 to 62 objects each, of
networks trained on a few hundred real segments) and chapter 8's per YCB mesh (23 to 40
objects each, of networks that never saw such shapes): 4 standard errors instead of 3. On
2026-12-21 the network trained on real segments alone named 16 and 10 of the 16 stacked
boxes right on an AVX2 machine and one with native bfloat16 (3 pooled standard errors:
4.8 items); on 2026-12-24 end-to-end 3D ShapeNets named 32 and 23 of the 40 chips cans at
real size right on the same two machine types (3 pooled standard errors: 8.8 items), the
same code giving both machines the same scans."""

RATE_WORDS = ("rate", "accuracy", "ci_", "share", "found", "segmented", "separated", "purity", "assigned")
"""Column names with these words hold shares in [0, 1], compared within 2 points."""
NUMBER_WORDS = ("_m", "error", "deg", "(cm)", "pixels", "width", "lifted", "time", "above")
"""Column names with these words hold measurements (metres, degrees, pixels), compared relatively."""


def _is_whole(x: float) -> bool:
    return float(x).is_integer()


def close(new, ref, kind: str = "auto", floor: float = 1e-3, rate_tol: float = 0.02,
          count_share: float = 0.02) -> bool:
    """Whether one cell of a regenerated table is within tolerance of the reference cell.

    ``kind`` is ``"rate"``, ``"count"``, ``"number"`` or ``"auto"`` (decided from the two
    values, as :func:`column_kind` decides for a column).

    Examples
    --------
    >>> close(0.951, 0.94), close(0.97, 0.94), close(301, 300), close("disk", "disk")
    (True, False, True, True)
    >>> close(1.0, 0.0, "rate")
    False
    """
    try:
        a, b = float(new), float(ref)
    except (TypeError, ValueError):
        return str(new) == str(ref)
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if kind == "auto":
        if 0.0 <= a <= 1.0 and 0.0 <= b <= 1.0 and not (_is_whole(a) and _is_whole(b)):
            kind = "rate"
        else:
            kind = "count" if _is_whole(a) and _is_whole(b) else "number"
    if kind == "rate":
        return abs(a - b) <= rate_tol + 1e-12
    if kind == "count" and _is_whole(a) and _is_whole(b):
        return abs(a - b) <= max(2.0, count_share * abs(b))
    return abs(a - b) <= max(0.05 * abs(b), floor)


def column_kind(name: str, values: pd.Series) -> str:
    """How a column is compared: ``text``, ``number`` or ``rate`` (by its name), ``count``, or ``auto``.

    Measurement and rate columns are known by their names (:data:`NUMBER_WORDS`,
    :data:`RATE_WORDS`); a column of whole numbers holds counts; any other column (one
    mixing counts and shares, as a table of measures does) is decided cell by cell.
    """
    v = pd.to_numeric(values, errors="coerce")
    if v.isna().all() and values.notna().any():
        return "text"
    low = str(name).lower()
    if any(w in low for w in NUMBER_WORDS):
        return "number"
    if any(w in low for w in RATE_WORDS):
        return "rate"
    finite = v.dropna()
    if len(finite) and (finite % 1 == 0).all():
        return "count"
    return "auto"


def _unseeded_tolerance(ref: pd.DataFrame, i: int, size: float, cell, new: pd.DataFrame | None = None,
                        col=None, sigmas: float = 3.0) -> dict:
    """Tolerance of a cell of CGAL's (clock-seeded) results: 5 points, or ``sigmas`` standard
    errors of the difference of two independent draws at the row's sample size where that
    is more.

    Its draws change from run to run, so the reference and the new table are two draws of
    one random quantity and their difference scatters by ``sqrt(2 p (1 - p) / n)``, ``p``
    pooled over both runs' ``rate``: on the 150 everyday objects of chapter 8 two runs gave
    126 and 118 successes, on its 325 surfaces at scale 1.5 two runs gave 285 and 267
    (2026-12-21: 5.5 points, beyond 3 standard errors of one draw). A Wilson bound may move
    as far as the successes that tolerance allows move it.

    >>> t = pd.DataFrame({"n": [325], "successes": [285], "rate": [285 / 325]})
    >>> round(_unseeded_tolerance(t, 0, 325, 285, t.assign(successes=267, rate=267 / 325))["rate_tol"], 3)
    0.084
    """
    tol = 0.05
    if size:
        share = "rate" if "rate" in ref.columns else col     # the row's rate, else a rate cell's own value
        rates = [pd.to_numeric(t[share], errors="coerce").iloc[i] for t in (ref, new)
                 if t is not None and share in t.columns and len(t) > i]
        rates = [float(r) for r in rates if pd.notna(r) and 0 <= r <= 1] or [0.5]
        p = sum(rates) / len(rates)
        tol = max(tol, sigmas * math.sqrt(2 * p * (1 - p) / size))
    out = {"rate_tol": tol}
    if size and str(col).startswith("ci_"):
        items = max(1, math.floor(tol * size + 1e-9))
        out["rate_tol"] = max(tol, _interval_step(ref, i, size, str(col), items) + 1e-9)
    try:
        out["count_share"] = max(0.05, tol * size / max(abs(float(cell)), 1.0))
    except (TypeError, ValueError):
        out["count_share"] = 0.05
    return out


def _statistical_tolerance(ref: pd.DataFrame, i: int, size: float, col, kind: str,
                           new: pd.DataFrame | None = None, sigmas: float = 3.0) -> dict:
    """Tolerance of a cell of a :data:`VARYING_FILES` table: 5 points, or 3 binomial standard
    errors of the share at the row's sample size ``size`` (0 when unknown) where that is
    more; a count of that sample (e.g. the trials that saw a hexahedron) within as many items.

    The share is the cell's own where it is one (a rate column), a count's over ``size``,
    and for a Wilson bound the row's ``rate``. Both runs are draws of the same quantity, so
    the share is pooled over the reference and the ``new`` table's row where that is given,
    and smoothed as ``(k + 1) / (n + 2)``: from the reference alone, 16 of 16 would allow
    under two items where a second draw easily gives 13.

    >>> t = pd.DataFrame({"trials": [20], "rate": [0.65], "predicted_cylinder": [15]})
    >>> round(_statistical_tolerance(t, 0, 20, "rate", "rate")["rate_tol"], 3)
    0.323
    >>> g = pd.DataFrame({"objects": [16], "end-to-end": [1.0]})
    >>> round(_statistical_tolerance(g, 0, 16, "end-to-end", "rate", g.assign(**{"end-to-end": [13 / 16]}))
    ...       ["rate_tol"], 3)
    0.242
    """
    def share(table):          # the cell, and its share in [0, 1] (NaN when not a number)
        try:
            v = float(table[col].iloc[i])
            if str(col).startswith("ci_") and "rate" in table.columns:
                v = float(table["rate"].iloc[i])
        except (TypeError, ValueError):
            return math.nan, math.nan
        return v, min(max(v if kind == "rate" or (kind == "auto" and 0 <= v <= 1) else v / size, 0.0), 1.0)

    v, p = share(ref)
    if not size or math.isnan(v):
        return {"rate_tol": 0.05, "count_share": 0.05}
    draws = [p] + [q for q in ([share(new)[1]] if new is not None else []) if not math.isnan(q)]
    p = (sum(draws) * size + 1) / (len(draws) * size + 2)
    tol = max(0.05, sigmas * math.sqrt(p * (1 - p) / size))
    return {"rate_tol": tol, "count_share": max(0.05, tol * size / max(abs(v), 1.0))}


def _interval_step(ref: pd.DataFrame, i: int, size: float, col: str, items: int = 1) -> float:
    """How far a row's 95 % Wilson bound ``col`` (``ci_low`` or ``ci_high``) moves when its
    successes change by up to ``items``: the interval's allowance that matches the rate's.

    One success more or less moves a rate by ``1 / n`` but its Wilson bounds by more near
    0 and 1 (9 of 10: 0.596; 8 of 10: 0.490; 297 of 300: 0.971, 293 of 300: 0.952).
    """
    from .eval.rates import wilson_interval

    n = int(round(size))
    if "successes" in ref.columns and pd.notna(ref["successes"].iloc[i]):
        k = int(ref["successes"].iloc[i])
    elif "rate" in ref.columns and pd.notna(ref["rate"].iloc[i]):
        k = int(round(float(ref["rate"].iloc[i]) * n))
    else:
        return 1.0 / size
    side = 0 if col.startswith("ci_low") else 1
    here = wilson_interval(k, n)[side]
    return max(abs(wilson_interval(j, n)[side] - here) for j in (k - items, k + items) if 0 <= j <= n)


def compare_tables(new: pd.DataFrame, ref: pd.DataFrame, name: str = "", varying: bool = False,
                   sigmas: float = 3.0) -> list[str]:
    """Differences out of tolerance between two tables (empty list: they agree).

    ``varying``: the table is one of :data:`VARYING_FILES` (wider tolerance, see there),
    compared within ``sigmas`` standard errors.
    """
    problems = []
    if list(new.columns) != list(ref.columns):
        return [f"{name}: columns differ: {list(new.columns)} vs reference {list(ref.columns)}"]
    if len(new) != len(ref):
        return [f"{name}: {len(new)} rows, reference has {len(ref)}"]
    unseeded = [any(w in " ".join(map(str, row)) for w in UNSEEDED_ROWS + VARYING_ROWS)
                for row in ref.astype(str).to_numpy()]
    size_col = next((c for c in SIZE_COLUMNS if c in ref.columns), None)
    sizes = [float(x) if size_col is not None and pd.notna(x) and float(x) > 0 else 0.0
             for x in (ref[size_col] if size_col is not None else [None] * len(ref))]
    for col in ref.columns:
        if col in SKIP_COLUMNS:
            continue
        unseeded_col = any(w in str(col) for w in UNSEEDED_ROWS)     # e.g. a "CGAL ... rate" column
        kind = column_kind(col, ref[col])
        floor = next((f for suffix, f in UNIT_FLOORS if str(col).endswith(suffix) or suffix in str(col)), 1e-3)
        for i, (a, b) in enumerate(zip(new[col], ref[col])):
            if unseeded[i] or unseeded_col:
                loose = _unseeded_tolerance(ref, i, sizes[i], b, new, col)
            elif varying:
                loose = _statistical_tolerance(ref, i, sizes[i], col, kind, new, sigmas)
            elif kind == "rate" and sizes[i] and str(col).startswith("ci_"):
                # the successes the rate's own tolerance allows (2 points, at least one item)
                items = max(1, math.floor(0.02 * sizes[i] + 1e-9))
                loose = {"rate_tol": max(0.02, _interval_step(ref, i, sizes[i], str(col), items) + 1e-9)}
            elif kind == "rate" and sizes[i]:
                loose = {"rate_tol": max(0.02, 1.0 / sizes[i] + 1e-9)}     # one item of a small sample
            else:
                loose = {}
            if not close(a, b, "auto" if kind == "text" else kind, floor, **loose):
                problems.append(f"{name}: row {i}, {col!r}: {a!r} vs reference {b!r}")
    return problems


def largest_rate_change(new: pd.DataFrame, ref: pd.DataFrame) -> float:
    """The largest difference between two tables over their rate columns (0 when none; for the report)."""
    worst = 0.0
    if list(new.columns) != list(ref.columns) or len(new) != len(ref):
        return float("nan")
    for col in ref.columns:
        if column_kind(col, ref[col]) == "rate":
            d = (pd.to_numeric(new[col], errors="coerce") - pd.to_numeric(ref[col], errors="coerce")).abs().max()
            worst = max(worst, float(d) if pd.notna(d) else 0.0)
    return worst


def compare_dirs(new_dir, ref_dir=None) -> list[str]:
    """Compare every reference CSV with its regenerated twin; missing files are differences too."""
    new_dir, ref_dir = Path(new_dir), Path(ref_dir) if ref_dir else paths.results_dir()
    refs = sorted(f for f in ref_dir.glob("*.csv") if f.name not in SKIP_FILES)
    if not refs:
        return [f"no reference CSV files in {ref_dir}"]
    problems = []
    for f in refs:
        g = new_dir / f.name
        if not g.is_file():
            problems.append(f"{f.name}: not regenerated (missing in {new_dir})")
            continue
        problems += compare_tables(pd.read_csv(g), pd.read_csv(f), f.name, varying=f.name in VARYING_FILES,
                                   sigmas=4.0 if f.name in GROUP_FILES else 3.0)
    return problems


def main(argv=None) -> int:
    """Command line: exit 0 when every table agrees within tolerance, 1 otherwise."""
    ap = argparse.ArgumentParser(prog="python -m repro.regress", description=__doc__.splitlines()[0])
    ap.add_argument("new_dir", help="folder of regenerated CSV files")
    ap.add_argument("ref_dir", nargs="?", default=None, help="reference folder (default: results/)")
    args = ap.parse_args(argv)
    problems = compare_dirs(args.new_dir, args.ref_dir)
    ref = Path(args.ref_dir) if args.ref_dir else paths.results_dir()
    n = len([f for f in ref.glob("*.csv") if f.name not in SKIP_FILES])
    if problems:
        print(f"figure regression FAILED: {len(problems)} difference(s) out of tolerance in {n} tables",
              file=sys.stderr)
        for p in problems:
            print("  " + p, file=sys.stderr)
        return 1
    print(f"figure regression passed: {n} tables agree with {ref} within tolerance")
    for f in sorted(f for f in ref.glob("*.csv") if f.name not in SKIP_FILES):
        d = largest_rate_change(pd.read_csv(Path(args.new_dir) / f.name), pd.read_csv(f))
        print(f"  {f.name:32s} largest rate change {100 * d:5.2f} points")
    return 0


if __name__ == "__main__":
    sys.exit(main())
