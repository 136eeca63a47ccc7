"""Segmentation against ground truth: surfaces found whole, objects separated, segment purity (chapter 2)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd


def _overlap(a: np.ndarray, b: np.ndarray):
    """Contingency of two label arrays over pixels where both are >= 0."""
    m = (a >= 0) & (b >= 0)
    pairs, counts = np.unique(np.stack([a[m], b[m]]), axis=1, return_counts=True)
    return pairs[0], pairs[1], counts


def score_surfaces(surface_id: np.ndarray, object_id: np.ndarray, segment_label: np.ndarray,
                   min_pixels: int = 100, cover: float = 0.8, purity: float = 0.8) -> pd.DataFrame:
    """One row per visible true surface with at least ``min_pixels`` pixels.

    Columns: ``object_id, surface_id, pixels, best_segment, coverage`` (share of the
    surface in its best segment), ``purity`` (share of that segment on the surface),
    ``pieces`` (segments holding >= 10 % of the surface), ``interior`` (its pixels whose
    whole 3 x 3 neighbourhood lies on it: a surface seen edge-on is a sliver with almost
    none, and a grid normal there mixes in its neighbours; NaN for unorganized labels),
    and the verdicts ``found``
    (coverage >= ``cover`` and purity >= ``purity``), ``over`` (split: best coverage
    below ``cover`` and at least two pieces) and ``under`` (merged: best purity below
    ``purity``).
    """
    sid, seg = np.asarray(surface_id).ravel(), np.asarray(segment_label).ravel()
    oid = np.asarray(object_id).ravel()
    ids, counts = np.unique(sid[sid >= 0], return_counts=True)
    seg_size = np.bincount(seg[seg >= 0]) if (seg >= 0).any() else np.zeros(0, int)
    s_ids, g_ids, inter = _overlap(sid, seg)
    rows = []
    for s, n in zip(ids, counts):
        if n < min_pixels:
            continue
        m = s_ids == s
        g, k = g_ids[m], inter[m]
        obj = int(oid[np.flatnonzero(sid == s)[0]])
        if len(g) == 0:
            rows.append(dict(object_id=obj, surface_id=int(s), pixels=int(n), best_segment=-1, coverage=0.0,
                             purity=0.0, pieces=0))
            continue
        j = int(np.argmax(k))
        rows.append(dict(object_id=obj, surface_id=int(s), pixels=int(n), best_segment=int(g[j]),
                         coverage=k[j] / n, purity=k[j] / seg_size[g[j]], pieces=int((k >= 0.1 * n).sum())))
    df = pd.DataFrame(rows, columns=["object_id", "surface_id", "pixels", "best_segment", "coverage", "purity",
                                     "pieces"])
    inner = interior_pixels(surface_id)
    df["interior"] = [inner.get(int(x), 0) for x in df.surface_id] if inner is not None else math.nan
    df["found"] = (df.coverage >= cover) & (df.purity >= purity)
    df["over"] = (df.coverage < cover) & (df.pieces >= 2)
    df["under"] = df.purity < purity
    return df


def interior_pixels(surface_id: np.ndarray) -> dict | None:
    """Per surface id: pixels whose eight neighbours carry the same id (None unless H x W)."""
    sid = np.asarray(surface_id)
    if sid.ndim != 2:
        return None
    c = sid[1:-1, 1:-1]
    same = c >= 0
    h, w = sid.shape
    for dv in (-1, 0, 1):
        for du in (-1, 0, 1):
            if dv or du:
                same &= sid[1 + dv: h - 1 + dv, 1 + du: w - 1 + du] == c
    ids, counts = np.unique(c[same], return_counts=True)
    return dict(zip(ids.tolist(), counts.tolist()))


def score_objects(object_id: np.ndarray, object_label: np.ndarray, share: float = 0.9) -> pd.DataFrame:
    """One row per true object: was it separated from the others and kept in one piece?

    ``assigned`` is the share of the object's pixels given to any found object (the rest
    went to the support band or were dropped); ``coverage`` the share of the *assigned*
    pixels in the best found object; ``purity`` that found object's share on this object.
    Separated: coverage and purity >= ``share``.
    """
    t, f = np.asarray(object_id).ravel(), np.asarray(object_label).ravel()
    ids, counts = np.unique(t[t >= 0], return_counts=True)
    f_size = np.bincount(f[f >= 0]) if (f >= 0).any() else np.zeros(0, int)
    t_ids, f_ids, inter = _overlap(t, f)
    rows = []
    for o, n in zip(ids, counts):
        m = t_ids == o
        if not m.any():
            rows.append(dict(object_id=int(o), pixels=int(n), assigned=0.0, coverage=0.0, purity=0.0))
            continue
        j = int(np.argmax(inter[m]))
        k, g, assigned = inter[m][j], f_ids[m][j], inter[m].sum()
        rows.append(dict(object_id=int(o), pixels=int(n), assigned=assigned / n, coverage=k / assigned,
                         purity=k / f_size[g]))
    df = pd.DataFrame(rows, columns=["object_id", "pixels", "assigned", "coverage", "purity"])
    df["separated"] = (df.coverage >= share) & (df.purity >= share)
    return df


def segment_purity(surface_id: np.ndarray, segment_label: np.ndarray) -> pd.DataFrame:
    """Per found segment: size and the share of its pixels on its majority true surface (-1 counts as a surface)."""
    sid, seg = np.asarray(surface_id).ravel(), np.asarray(segment_label).ravel()
    m = seg >= 0
    pairs, counts = np.unique(np.stack([seg[m], sid[m]]), axis=1, return_counts=True)
    df = pd.DataFrame({"segment": pairs[0], "surface": pairs[1], "n": counts})
    g = df.groupby("segment")["n"]
    return pd.DataFrame({"size": g.sum(), "purity": g.max() / g.sum()}).reset_index()


MIN_INTERIOR = 50
"""Interior pixels (:func:`interior_pixels`) of a surface that is more than an edge-on sliver."""


def summarize_segmentation(surfaces: pd.DataFrame, objects: pd.DataFrame, purity: pd.DataFrame) -> dict:
    """The headline rates of a segmentation run (fractions in [0, 1])."""
    return {
        "surfaces": len(surfaces),
        "found": float(surfaces.found.mean()) if len(surfaces) else math.nan,
        "found_interior": float(surfaces.found[surfaces.interior >= MIN_INTERIOR].mean())
        if len(surfaces) and (surfaces.interior >= MIN_INTERIOR).any() else math.nan,
        "surfaces_interior": int((surfaces.interior >= MIN_INTERIOR).sum()) if len(surfaces) else 0,
        "over_segmented": float(surfaces.over.mean()) if len(surfaces) else math.nan,
        "under_segmented": float(surfaces.under.mean()) if len(surfaces) else math.nan,
        "objects": len(objects),
        "objects_separated": float(objects.separated.mean()) if len(objects) else math.nan,
        "object_pixels_assigned": float((objects.assigned * objects.pixels).sum() / objects.pixels.sum())
        if len(objects) else math.nan,
        "segments": len(purity),
        "pixel_weighted_purity": float((purity["size"] * purity["purity"]).sum() / purity["size"].sum())
        if len(purity) else math.nan,
    }


def evaluate_segmentation(scans, cfg=None, progress: bool = False):
    """Segment every scan and score it against its ground truth.

    Returns
    -------
    summary : dict
        :func:`summarize_segmentation` of all scans, for the step-2 result and (keys
        prefixed ``step1_``) for step 1 alone.
    surfaces : pandas.DataFrame
        :func:`score_surfaces` rows of every scan (step 2), with ``scene`` and ``surface_primitive``.
    """
    import warnings

    from ..primitives import SurfacePrimitive
    from ..progress import bar
    from ..segmentation import SegmentationConfig, SegmentationWarning, segment

    cfg = cfg or SegmentationConfig()
    rows = {"step1": ([], [], []), "step2": ([], [], [])}
    for i, scan in enumerate(bar(scans, desc="segmentation", enabled=progress)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SegmentationWarning)
            seg = segment(scan, cfg)
        lab = scan.labels
        for key, labels in (("step1", seg.step1_label), ("step2", seg.segment_label)):
            s = score_surfaces(lab["surface_id"], lab["object_id"], labels)
            s["scene"] = i
            sp, sid = lab["surface_primitive"].ravel(), lab["surface_id"].ravel()
            order = np.argsort(sid, kind="stable")
            pos = np.searchsorted(sid[order], s.surface_id.to_numpy())
            s["surface_primitive"] = [SurfacePrimitive(int(x)).label for x in sp[order][pos]]
            rows[key][0].append(s)
            o = score_objects(lab["object_id"], seg.object_label)
            o["scene"] = i
            rows[key][1].append(o)
            rows[key][2].append(segment_purity(lab["surface_id"], labels))
    summary = {}
    tables = {}
    for key, (s, o, p) in rows.items():
        s, o, p = (pd.concat(x, ignore_index=True) for x in (s, o, p))
        prefix = "" if key == "step2" else "step1_"
        summary.update({prefix + k: v for k, v in summarize_segmentation(s, o, p).items()})
        tables[key] = s
    return summary, tables["step2"]


def segmentation_sweep(scans, parameter: str, values, base=None) -> pd.DataFrame:
    """Scores of the segmentation when one threshold of ``base`` takes each of ``values``."""
    import dataclasses

    from ..segmentation import SegmentationConfig

    base = base or SegmentationConfig()
    rows = []
    for v in values:
        summary, _ = evaluate_segmentation(scans, dataclasses.replace(base, **{parameter: v}))
        rows.append({"parameter": parameter, "value": v, **summary})
    return pd.DataFrame(rows)
