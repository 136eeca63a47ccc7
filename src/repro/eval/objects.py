"""The object split against labelled objects: found whole, over- and under-segmented, weighted overlap.

Scored per true object (in mOSD: per labelled visible part, as the database intends for
model-free methods): the estimated object holding most of its points is its *best*
estimate; ``coverage`` is the share of the object's points in it, ``foreign`` the share
of that estimate's points that belong to anything else (other objects, the table). Other
parts of the same object are not foreign: a pot's lid joined to the pot is not two
objects in one (mOSD labels a pot's body, lid and handles as parts of one object).

- **found whole**: ``coverage >= 0.8`` and ``foreign <= 0.2``;
- **over-segmented**: not found whole, its points spread over two or more estimates that
  each hold at least 10 % of them (one object split in several);
- **under-segmented**: ``foreign > 0.2`` (its best estimate is mostly something else:
  several objects in one);
- **weighted overlap** (the measure of the OSD literature, e.g. Stein et al. 2014): the
  intersection over union of each object with its best estimate, weighted by the
  object's size.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

FOUND_COVER = 0.8
FOUND_FOREIGN = 0.2
PART_SHARE = 0.1
MIN_POINTS = 100
"""Objects with fewer labelled points are not scored (a sliver of an occluded object)."""


def score_split(truth: np.ndarray, estimate: np.ndarray, valid: np.ndarray | None = None,
                min_points: int = MIN_POINTS, owner=None) -> pd.DataFrame:
    """One row per true object of one scan.

    Parameters
    ----------
    truth : array of int
        True object per point (>= 0), or -1 for the support and background.
    estimate : array of int
        Estimated object per point (>= 0), -1 for support, invalid or unassigned.
    valid : array of bool, optional
        Points to count (default: all).
    owner : callable, optional
        Maps true labels to the object they belong to (mOSD: ``label // 10``); parts of
        one owner are not foreign to each other. Default: every label its own object.

    Returns
    -------
    pandas.DataFrame
        ``object, points, best, coverage, foreign, iou, parts, found, over, under``.

    Examples
    --------
    >>> t = np.array([0, 0, 0, 0, 1, 1, 1, 1, -1, -1])
    >>> e = np.array([5, 5, 5, 5, 5, 5, 5, 5, -1, -1])     # two objects merged
    >>> score_split(t, e, min_points=1)[["found", "under"]].values.tolist()
    [[False, True], [False, True]]
    """
    t, e = np.asarray(truth).ravel(), np.asarray(estimate).ravel()
    m = np.ones(len(t), bool) if valid is None else np.asarray(valid).ravel()
    t, e = t[m], e[m]
    own = (lambda x: x) if owner is None else owner
    est_size = np.bincount(e[e >= 0]) if (e >= 0).any() else np.zeros(0, int)
    rows = []
    for obj in np.unique(t[t >= 0]):
        mine = t == obj
        n = int(mine.sum())
        if n < min_points:
            continue
        ids, counts = np.unique(e[mine & (e >= 0)], return_counts=True)
        if len(ids):
            k = int(np.argmax(counts))
            best, inside = int(ids[k]), int(counts[k])
            size = int(est_size[best])
            kin = int(((e == best) & (t >= 0) & (own(np.maximum(t, 0)) == own(obj))).sum())   # this object's parts
        else:
            best, inside, size, kin = -1, 0, 0, 0
        coverage = inside / n
        foreign = 1 - kin / size if size else 0.0
        iou = inside / (n + size - inside) if n + size - inside else 0.0
        parts = int((counts >= PART_SHARE * n).sum()) if len(ids) else 0
        found = coverage >= FOUND_COVER and foreign <= FOUND_FOREIGN
        rows.append({"object": int(obj), "points": n, "best": best, "coverage": coverage, "foreign": foreign,
                     "iou": iou, "parts": parts, "found": bool(found),
                     "over": bool(not found and parts >= 2), "under": bool(foreign > FOUND_FOREIGN)})
    return pd.DataFrame(rows, columns=["object", "points", "best", "coverage", "foreign", "iou", "parts", "found",
                                       "over", "under"])


def summarize_split(objects: pd.DataFrame) -> dict:
    """``objects, found_whole, over_segmented, under_segmented, weighted_overlap`` of scored objects."""
    if not len(objects):
        return {"objects": 0, "found_whole": np.nan, "over_segmented": np.nan, "under_segmented": np.nan,
                "weighted_overlap": np.nan}
    w = objects.points.to_numpy(float)
    return {"objects": int(len(objects)), "found_whole": float(objects.found.mean()),
            "over_segmented": float(objects.over.mean()), "under_segmented": float(objects.under.mean()),
            "weighted_overlap": float((w * objects.iou).sum() / w.sum())}


def split_table(per_scene: pd.DataFrame, by: str = "group") -> pd.DataFrame:
    """:func:`summarize_split` per ``by`` value of a concatenation of :func:`score_split` tables, and overall."""
    rows = [{by: key, **summarize_split(g)} for key, g in per_scene.groupby(by, sort=False)]
    rows.append({by: "all", **summarize_split(per_scene)})
    return pd.DataFrame(rows)


def evaluate_split(scans, cfg=None, owner=None, meta_keys=("scene", "group")) -> "pd.DataFrame":
    """Segment every scan with ``cfg`` and score its object split (:func:`score_split`).

    Each scan's rows get the ``meta_keys`` of its ``meta`` that it has, and ``kind`` (the
    contact-scene group kind of each object) where the scan records one.
    """
    import warnings

    from ..segmentation import SegmentationConfig, SegmentationWarning, segment

    cfg = cfg or SegmentationConfig()
    rows = []
    for scan in scans:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SegmentationWarning)
            seg = segment(scan, cfg)
        t = score_split(scan.labels["object_id"], seg.object_label, scan.valid, owner=owner)
        for k in meta_keys:
            if k in scan.meta:
                t[k] = scan.meta[k]
        if "kinds" in scan.meta:
            t["kind"] = [scan.meta["kinds"][o] for o in t.object]
        rows.append(t)
    return pd.concat(rows, ignore_index=True) if rows else score_split(np.zeros(0), np.zeros(0))


def side_by_side(table: pd.DataFrame, by: str = "group", order=None,
                 measures=("found_whole", "under_segmented"), labels: dict | None = None) -> pd.DataFrame:
    """Rows of :func:`split_table` for several ``method`` values, one row per ``by`` value:
    the object count once, then each measure as a percentage per method (``"found whole,
    <method>"``, or ``labels[method]`` in place of the method's name: short headings keep
    a table of three methods within the page), in ``order`` of ``by`` values where given.

    Examples
    --------
    >>> t = pd.DataFrame({"method": ["a", "b"], "group": ["boxes"] * 2, "objects": [4, 4],
    ...                   "found_whole": [0.5, 1.0], "under_segmented": [0.5, 0.0]})
    >>> side_by_side(t).loc["boxes"].astype(str).tolist()
    ['4', '50.0 %', '100.0 %', '50.0 %', '0.0 %']
    """
    from .rates import pct

    methods = list(dict.fromkeys(table.method))
    keys = list(order) if order is not None else list(dict.fromkeys(table[by]))
    t = table.set_index([by, "method"])
    out = pd.DataFrame(index=pd.Index(keys, name=by))
    out["objects"] = [int(t.loc[(k, methods[0]), "objects"]) for k in keys]
    for m in measures:
        heading = m.replace("_segmented", "-segmented").replace("_", " ")
        for method in methods:
            out[f"{heading}, {(labels or {}).get(method, method)}"] = [pct(t.loc[(k, method), m]) for k in keys]
    return out


def sweep_split(scans, cfg, field: str, values, owner=None) -> pd.DataFrame:
    """:func:`split_table` over ``scans`` for every value of one :class:`~repro.segmentation.SegmentationConfig`
    field (``cfg`` with ``field`` replaced), the value in a column of its own name."""
    import dataclasses

    return pd.concat([split_table(evaluate_split(scans, dataclasses.replace(cfg, **{field: v}), owner=owner))
                      .assign(**{field: v}) for v in values], ignore_index=True)


def chosen_setting(sweep: pd.DataFrame, field: str, group: str = "all", prefer=max):
    """The value of ``field`` that finds most objects of ``group`` whole in a :func:`sweep_split`
    table; among equally good values, ``prefer`` picks (by default the largest).

    >>> t = pd.DataFrame({"group": ["all"] * 3, "band": [2, 3, 4], "found_whole": [0.8, 0.9, 0.9]})
    >>> float(chosen_setting(t, "band")), float(chosen_setting(t, "band", prefer=min))
    (4.0, 3.0)
    """
    rows = sweep[sweep.group == group]
    return prefer(rows.loc[rows.found_whole == rows.found_whole.max(), field].tolist())
