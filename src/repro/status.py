"""The README's status table, made from ``results/`` (never typed by hand).

``python -m repro.status`` prints the table; ``--write README.md`` puts it between the
README's ``<!-- status -->`` markers; ``--check README.md`` exits 1 when the README's
table is not the one ``results/`` gives (a test runs it).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from . import paper, paths

BEGIN, END = "<!-- status: made by `python -m repro.status --write README.md` -->", "<!-- /status -->"


def _pct(x) -> str:
    return f"{100 * float(x):.1f} %"


def _rate(table: pd.DataFrame, column: str, name: str, key: str = "method") -> float:
    return float(table.loc[table[key] == name, column].iloc[0])


def rows(results: Path) -> list[tuple[str, str, str, str]]:
    """``(what, ours, paper, chapter)`` rows of the status table, from the CSV files in ``results``."""
    r = Path(results)
    read = lambda name: pd.read_csv(r / name)            # noqa: E731
    seg = read("segmentation_scores.csv").set_index("measure")["step 2"]
    val = read("network_validation.csv").iloc[0]
    f7, f8, f11 = read("fig7.csv"), read("fig8.csv"), read("fig11.csv")
    approx = read("approximation_scores.csv").iloc[0]
    times = read("run_times.csv") if (r / "run_times.csv").is_file() else None
    proposed7, proposed8 = "proposed (3D ShapeNets surfaces)", "proposed (surfaces + fusion)"
    e2e, cgal = "end-to-end 3D ShapeNets", "Efficient RANSAC (CGAL)"
    out = [
        ("visible surfaces segmented whole (step 2)", _pct(seg["found as one segment"]), "—", "2"),
        ("objects separated", _pct(seg["objects separated"]), "—", "2"),
        ("surface classifier, validation segments", _pct(val.accuracy), "—", "3"),
        ("Figure 7: surface primitive, proposed / RANSAC / Efficient RANSAC (CGAL)",
         " / ".join(_pct(_rate(f7, "rate", m)) for m in (proposed7, "RANSAC", cgal)),
         f"{_pct(paper.FIG7_SURFACE_PRIMITIVE['proposed'])} / {_pct(paper.FIG7_SURFACE_PRIMITIVE['RANSAC'])} / —",
         "6"),
        ("Figure 8: object primitive, proposed / end-to-end 3D ShapeNets / Efficient RANSAC (CGAL) / curvature",
         " / ".join(_pct(_rate(f8, "rate", m)) for m in (proposed8, e2e, cgal, "curvature")),
         f"{_pct(paper.FIG8_OBJECT_PRIMITIVE['proposed'])} / {_pct(paper.FIG8_OBJECT_PRIMITIVE[e2e])} / — / —", "6"),
        ("median size error of the fitted primitives", f"{1000 * approx.median_size_error_m:.1f} mm", "—", "4"),
    ]
    if (r / "object_split_real.csv").is_file():
        real, contact = read("object_split_real.csv"), read("object_split_contact.csv")
        pick = lambda t, key, m: _pct(t[(t[key] == "all") & t.method.str.startswith(m)].found_whole.iloc[0])  # noqa: E731
        test = real[real.split == "test"]
        stacks = real.method.str.startswith("convexity split with stack cuts").any()
        methods = ["Euclidean", "convexity split (", "convexity split with stack cuts ("][:3 if stacks else 2]
        band = "convexity split with stack cuts, support band"          # chapter 2's band for recordings
        real_methods = methods + ([band] if test.method.str.startswith(band).any() else [])
        out += [
            ("real Kinect recordings (mOSD test split): objects found whole, Euclidean clustering / our convexity "
             "split" + (" / with stack cuts" if stacks else "")
             + (" / with the support band chosen on the learn split" if len(real_methods) > len(methods) else ""),
             " / ".join(pick(test, "group", m) for m in real_methods), "—", "2"),
            ("simulated objects that touch (contact scenes): found whole, Euclidean clustering / our convexity split"
             + (" / with stack cuts" if stacks else ""),
             " / ".join(pick(contact, "kind", m) for m in methods), "—", "2"),
        ]
    if (r / "fig8_real.csv").is_file():
        f7r, f8r = read("fig7_real.csv"), read("fig8_real.csv")
        f7r, f8r = f7r[f7r.objects == "all"], f8r[f8r.objects == "all"]
        both = "proposed, trained on simulated + real segments"
        out += [
            ("real Kinect recordings (mOSD test split), Figure 7: surfaces, proposed (simulated training / "
             "simulated + real) / RANSAC",
             " / ".join(_pct(_rate(f7r, "rate", m)) for m in (proposed7, both, "RANSAC")),
             f"{_pct(paper.FIG7_SURFACE_PRIMITIVE['proposed'])} / — / {_pct(paper.FIG7_SURFACE_PRIMITIVE['RANSAC'])}",
             "9"),
            ("real Kinect recordings, Figure 8: objects, proposed (simulated training / simulated + real) / "
             "end-to-end 3D ShapeNets",
             " / ".join(_pct(_rate(f8r, "rate", m)) for m in (proposed8, both, e2e)),
             f"{_pct(paper.FIG8_OBJECT_PRIMITIVE['proposed'])} / — / {_pct(paper.FIG8_OBJECT_PRIMITIVE[e2e])}", "9"),
        ]
        ours = f8r[f8r.method == "ours: convexity split + simulated + real network"]
        if len(ours):
            out.append(("the same with our convexity split (simulated + real network)", _pct(ours.rate.iloc[0]),
                        "—", "9"))
        step2 = [(m, name) for m, name in (("proposed, step 2's angle chosen on the learn split", "simulated network"),
                                           ("proposed, step 2's angle from the learn split, trained on real segments",
                                            "real network"))
                 if (f8r.method == m).any()]
        if step2:
            out.append(("the same, paper's split, with step 2's angle chosen on the learn split: "
                        + " / ".join(name for _, name in step2),
                        " / ".join(_pct(_rate(f8r, "rate", m)) for m, _ in step2), "—", "9"))
        rec = f8r[f8r.method == "ours: convexity split + step 2's angle from the learn split, trained on real segments"]
        band = f8r[f8r.method == ("ours: convexity split + step 2's angle and support band from the learn split, "
                                  "trained on real segments")]
        if len(rec):                                 # results from before the band row: that row alone
            shown = [rec, band] if len(band) else [rec]
            bands = ", at the simulated scans' support band / at the band from the learn split" if len(band) else ""
            out.append(("the same with our convexity split, step 2's angle from the learn split and the real network"
                        + bands + " (what `repro approximate` runs on recordings)",
                        " / ".join(_pct(r.rate.iloc[0]) for r in shown), "—", "9"))
        sq = "superquadric (least squares)"
        if (f8.method == sq).any() and (f8r.method == sq).any():
            sq_ours = f8r[f8r.method == "ours: convexity split + superquadric"]
            out.append(("superquadric peer (beyond the paper), objects: simulated (ch. 6) / real, paper's split"
                        + (" / real, our convexity split" if len(sq_ours) else ""),
                        " / ".join([_pct(_rate(f8, "rate", sq)), _pct(_rate(f8r, "rate", sq))]
                                   + [_pct(x) for x in sq_ours.rate.iloc[:1]]), "—", "6, 9"))
        vote = f8r[f8r.method.str.startswith("ours: vote of")]
        if len(vote):
            out.append(("real objects, a vote of the recordings' network, end-to-end 3D ShapeNets and the superquadric"
                        " (beyond the paper)", _pct(vote.rate.iloc[0]), "—", "9"))
    if (r / "everyday_surfaces.csv").is_file():
        s, o, g = read("everyday_surfaces.csv"), read("everyday_objects.csv"), read("everyday_grasps.csv")
        scales = sorted(s.scale.unique())
        at = lambda t, m: " / ".join(_pct(t[(t.scale == x) & (t.method == m)].rate.iloc[0]) for x in scales)  # noqa: E731
        label = " and ".join(f"×{x:g}" for x in scales)
        out += [
            (f"everyday objects (YCB meshes, {label}): surfaces, proposed / RANSAC",
             f"{at(s, proposed7)} and {at(s, 'RANSAC')}", "—", "8"),
            (f"everyday objects ({label}): objects, proposed / end-to-end / curvature",
             f"{at(o, proposed8)}; {at(o, e2e)}; {at(o, 'curvature')}", "—", "8"),
        ]
        vote = next((m for m in o.method.unique() if m.startswith("ours: vote of")), None)
        if vote and (o.method == "superquadric (least squares)").any():
            out.append((f"everyday objects ({label}): objects, superquadric peer / a vote of the proposed method, "
                        "end-to-end and the superquadric (beyond the paper)",
                        f"{at(o, 'superquadric (least squares)')}; {at(o, vote)}", "—", "8"))
        rounded = "ours: network trained with rounded shapes"
        if (o.method == rounded).any() and (s.method == rounded).any():
            vote_r = next((m for m in o.method.unique() if m.startswith("ours: vote of three, network trained")), None)
            out.append((f"everyday objects ({label}), a network trained also on simulated rounded boxes and cans "
                        "(beyond the paper): surfaces / objects" + (" / its vote of three" if vote_r else ""),
                        f"{at(s, rounded)}; {at(o, rounded)}" + (f"; {at(o, vote_r)}" if vote_r else ""), "—", "8"))
        out += [
            ("everyday objects grasped (pybullet, JACO2), the paper's rules: "
             + " / ".join(g["mesh"].str.replace("Ycb", "")),
             " / ".join(str(int(k)) for k in g.successes) + f" of {int(g.trials.iloc[0])} trials", "—", "8"),
        ]
        if (r / "everyday_grasps_ours.csv").is_file():
            f = read("everyday_grasps_ours.csv")
            out.append(("the same with our four additions (box fallback, closing-sweep check, lying cylinders from above, "
                        "grasps from the points)",
                        " / ".join(str(int(k)) for k in f.successes) + f" of {int(f.trials.iloc[0])} trials", "—",
                        "8"))
        if (r / "everyday_grasps_rounded.csv").is_file():
            f = read("everyday_grasps_rounded.csv")
            out.append(("the same, with the network trained also on rounded shapes (beyond the paper)",
                        " / ".join(str(int(k)) for k in f.successes) + f" of {int(f.trials.iloc[0])} trials", "—",
                        "8"))
    out.append(("Figure 11: grasp success, hexahedron / cylinder / sphere (pybullet, JACO2)",
                " / ".join(_pct(x) for x in f11.rate) + f" ({int(f11.successes.sum())} of {int(f11.trials.sum())} trials)",
                " / ".join(_pct(paper.FIG11_GRASP_SUCCESS[p]) for p in f11.primitive), "7"))
    if times is not None:
        out.append(("full reproduction, every notebook (this run's machine)",
                    f"{times.seconds.sum() / 60:.1f} min", "—", "Performance"))
    return out


def table(results: Path | None = None) -> str:
    """The status table as Markdown, between its markers."""
    body = ["| what | ours | paper | chapter |", "|---|---|---|---|"]
    body += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows(results or paths.results_dir())]
    return "\n".join([BEGIN, *body, END])


def replace_block(text: str, block: str) -> str:
    """``text`` with its status block replaced by ``block``.

    Raises
    ------
    ValueError
        When the markers are missing.
    """
    i, j = text.find(BEGIN), text.find(END)
    if i < 0 or j < i:
        raise ValueError(f"no status block (a line {BEGIN!r} ... {END!r}) in the file")
    return text[:i] + block + text[j + len(END):]


def main(argv=None) -> int:
    """``python -m repro.status [--write FILE | --check FILE] [--results DIR]``."""
    ap = argparse.ArgumentParser(prog="python -m repro.status", description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--write", metavar="FILE", help="replace FILE's status block with the table")
    g.add_argument("--check", metavar="FILE", help="exit 1 when FILE's status block differs from the table")
    ap.add_argument("--results", default=None, help="results folder (default: results/)")
    args = ap.parse_args(argv)
    try:
        block = table(Path(args.results) if args.results else None)
        if not (args.write or args.check):
            print(block)
            return 0
        f = Path(args.write or args.check)
        text = f.read_text()
        new = replace_block(text, block)
    except (OSError, ValueError, KeyError, IndexError) as e:
        print(f"repro.status: error: {e}", file=sys.stderr)
        return 2
    if args.write:
        f.write_text(new)
        return 0
    if new != text:
        print(f"repro.status: the status table of {f} is not the one results/ gives; "
              f"run: python -m repro.status --write {f}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
