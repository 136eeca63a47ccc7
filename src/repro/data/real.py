"""The two Point Cloud Library scans of ``data/real/``: which estimated object is which.

``data/real/objects.json`` is our annotation: one image pixel inside each object a person
would name, and the primitive that person would give it (``null`` where none is clear).
It is used to label the book's tables of these scans and nothing else: the scans are
test data, never used to train or tune.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from .. import paths


def annotation(name: str) -> list[dict]:
    """The annotated objects of the scan file ``name`` (empty for a scan we did not annotate)."""
    table = json.loads((paths.data_dir() / "real" / "objects.json").read_text())
    return table.get(name, [])


def _label_at(labels: np.ndarray, pixel, reach: int = 12) -> int:
    """The object label at ``pixel``, or the nearest labelled pixel within ``reach`` pixels (-1: none)."""
    r, c = pixel
    r0, c0 = max(r - reach, 0), max(c - reach, 0)          # the window's corner in the image
    win = labels[r0:r + reach + 1, c0:c + reach + 1]
    rows, cols = np.nonzero(win >= 0)
    if rows.size == 0:
        return -1
    k = np.argmin((rows + r0 - r) ** 2 + (cols + c0 - c) ** 2)
    return int(win[rows[k], cols[k]])


def object_table(name: str, result, min_points: int = 3000) -> pd.DataFrame:
    """One row per annotated object of scan ``name`` and per other estimated object of at
    least ``min_points`` points: what it is, what the method made of it and whether that
    is right (empty where the annotation gives no primitive)."""
    labels = result.segmentation.object_label
    by_label = {o.object_label: o for o in result.objects}
    rows, named = [], set()
    for a in annotation(name):
        k = _label_at(labels, a["pixel"])
        o = by_label.get(k)
        named.add(k)
        rows.append({"object": a["name"], "true primitive": a["primitive"] or "(none clear)",
                     "found as": o.primitive.label if o else "not found", "points": o.points if o else 0,
                     "segments": len(o.segments) if o else 0,
                     "extents (cm)": _extents(o), "right": "" if not a["primitive"] or not o
                     else ("yes" if o.primitive.label == a["primitive"] else "no")})
    for o in result.objects:
        if o.object_label not in named and o.points >= min_points:
            rows.append({"object": "not a desk object (border clutter)", "true primitive": "—",
                         "found as": o.primitive.label, "points": o.points, "segments": len(o.segments),
                         "extents (cm)": _extents(o), "right": ""})
    return pd.DataFrame(rows)


def _extents(o) -> str:
    return " × ".join(f"{100 * x:.1f}" for x in o.fit.extents) if o is not None and o.fit is not None else ""
