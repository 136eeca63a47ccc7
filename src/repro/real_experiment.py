"""Figures 7 and 8 on real Kinect recordings: mOSD's scenes with our shape labels.

The modified Object Segmentation Database (:mod:`repro.data.mosd`) labels every point
with the object it belongs to but says nothing of shapes. ``data/real/mosd/shapes.csv``
is our annotation, made by looking at each scene's colour image with the objects
outlined (chapter 9 shows the contact sheet): per object (mOSD's ``label // 10``) its
object primitive (``hexahedron``, ``cylinder``, ``sphere``, or ``other`` for bowls, the
pot with handles, the hexagonal tube, packets and whatever fits none), its pose
(``standing``, ``lying``, ``on another object``) and a note.

**Surface ground truth** (:func:`surface_truth`) follows from the object's label and
the point normals, per point:

* a hexahedron's points are on rectangles;
* a cylinder's points are on a disk where their normal lies within
  :data:`DISK_ANGLE` degrees of the cylinder's axis, on the cylindrical surface
  elsewhere; the axis is the table's normal for a standing cylinder and the horizontal
  direction its normals fit best for a lying one (:func:`cylinder_axis`);
* a sphere's points are on a spherical cap;
* ``other`` objects, the table and unlabelled points have none.

A segment's truth is then, as on simulated scans, the majority truth of its points.
``other`` objects are reported apart and never counted right or wrong for a class. The
networks that learn from real segments are :mod:`repro.real_training`'s.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd

from . import fusion
from .data import mosd
from .io import Scan
from .approximation_experiment import proposed_labels, proposed_object_labels, surface_rows  # noqa: F401  (re-exported: chapter 9 calls them here)
from .primitives import NONE, ObjectPrimitive, SurfacePrimitive
from .segmentation import SegmentationConfig, SegmentationWarning, segment

SHAPES_FILE = "shapes.csv"
"""Our shape labels, in :func:`repro.data.mosd.data_folder`."""

CLASSES = tuple(o.label for o in ObjectPrimitive)
"""Object primitives a labelled object can have besides ``other``."""

OTHER = "other"
POSES = ("standing", "lying", "on another object")

DISK_ANGLE = 30.0
"""A cylinder's point is on a disk when its normal is within this angle (degrees) of the axis."""

COLUMNS = ("scene", "object", "primitive", "pose", "note")


class LabelError(ValueError):
    """The shape-label table is missing, malformed or does not match the scenes."""


def shapes(path=None) -> pd.DataFrame:
    """Our shape labels (``scene, object, primitive, pose, note``), checked.

    Raises
    ------
    LabelError
        A missing file, a missing column, an unknown primitive or pose, or an object
        labelled twice (one line naming the first problem).
    """
    f = mosd.data_folder() / SHAPES_FILE if path is None else path
    try:
        t = pd.read_csv(f, dtype={"scene": str, "object": int, "primitive": str, "pose": str}, keep_default_na=False)
    except FileNotFoundError as e:
        raise LabelError(f"{f}: no such file (the shape labels of the mOSD scenes)") from e
    missing = [c for c in COLUMNS if c not in t.columns]
    if missing:
        raise LabelError(f"{f}: missing column(s) {missing}; expected {list(COLUMNS)}")
    bad = t[~t.primitive.isin(CLASSES + (OTHER,))]
    if len(bad):
        r = bad.iloc[0]
        raise LabelError(f"{f}: {r.scene} object {r.object}: primitive {r.primitive!r} is none of "
                         f"{list(CLASSES + (OTHER,))}")
    bad = t[~t.pose.isin(POSES)]
    if len(bad):
        r = bad.iloc[0]
        raise LabelError(f"{f}: {r.scene} object {r.object}: pose {r.pose!r} is none of {list(POSES)}")
    dup = t[t.duplicated(["scene", "object"])]
    if len(dup):
        r = dup.iloc[0]
        raise LabelError(f"{f}: {r.scene} object {r.object} is labelled twice")
    t["split"] = [mosd.parse_name(s)[0] for s in t.scene]
    t["group"] = [mosd.group(s) for s in t.scene]
    return t


def _residual(normals: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Degrees each normal is off the nearer of a disk's normal (along ``axis``) and the side's (across it)."""
    t = np.degrees(np.arccos(np.clip(np.abs(normals @ axis), 0.0, 1.0)))
    return np.minimum(t, 90.0 - t)


def cylinder_axis(normals: np.ndarray, support_normal, pose: str = "on another object") -> np.ndarray:
    """The axis of a cylinder seen with these unit normals (N x 3), given the table's normal and our pose label.

    A cylinder's disks have normals along its axis and its side normals across it.
    Standing, the axis is the table's normal. Lying, it is horizontal: one of the two
    principal directions of the normals projected onto the table (the side's normals
    are spread across the axis, the disk's along it), the one the normals fit better
    (the smaller mean of :func:`_residual`). On another object, whichever of the three
    fits best.

    Examples
    --------
    >>> t = np.linspace(0, np.pi, 50)
    >>> side = np.stack([np.cos(t), np.zeros(50), np.sin(t)], 1)      # lying, axis along y
    >>> np.round(np.abs(cylinder_axis(side, [0, 0, 1], "lying")), 3).tolist()
    [0.0, 1.0, 0.0]
    >>> lid = np.tile([0.0, 1.0, 0.0], (200, 1))                      # a tin on its rim, lid in view
    >>> np.round(np.abs(cylinder_axis(np.vstack([lid, side]), [0, 0, 1], "lying")), 3).tolist()
    [0.0, 1.0, 0.0]
    """
    up = np.asarray(support_normal, float)
    up = up / np.linalg.norm(up)
    if pose == "standing":
        return up
    n = np.asarray(normals, float)
    n = n[np.all(np.isfinite(n), axis=1)]
    if len(n) < 3:
        return up
    e1 = np.cross(up, [1.0, 0.0, 0.0] if abs(up[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(up, e1)
    flat = n @ np.stack([e1, e2], 1)                    # the normals projected onto the table, in (e1, e2)
    _, v = np.linalg.eigh(flat.T @ flat)
    cands = [v[0, k] * e1 + v[1, k] * e2 for k in (1, 0)]   # the two horizontal principal directions
    if pose != "lying":
        cands.append(up)
    cost = [float(np.mean(_residual(n, a))) for a in cands]
    return cands[int(np.argmin(cost))]


NORMAL_RADIUS_PX = 3
"""Normals for the surface ground truth come from 7 x 7 pixel windows: the recordings' noise
makes those of the segmentation's 3 x 3 windows too rough to tell a disk from the side."""


def object_ids(scan: Scan) -> np.ndarray:
    """mOSD's object per point (``label // 10`` of labels >= 20), -1 for the table, invalid points and the rest."""
    lab = np.asarray(scan.labels["object_id"])
    return np.where(lab >= 20, lab // 10, -1)


def surface_truth(scan: Scan, labels: pd.DataFrame, support_normal) -> np.ndarray:
    """The true surface primitive of each point (:data:`~repro.primitives.NONE` where none), by the rule above.

    ``labels`` holds the shape labels of this scene (rows of :func:`shapes`);
    ``support_normal`` the table's normal. The normals are those of
    :func:`repro.segmentation.grid_normals` over :data:`NORMAL_RADIUS_PX` pixels.
    """
    from .segmentation import grid_normals

    ids = object_ids(scan)
    obj = ids.ravel()
    nrm = grid_normals(np.asarray(scan.points, float), ids >= 0, NORMAL_RADIUS_PX).reshape(-1, 3)
    ok = np.all(np.isfinite(nrm), axis=1)
    out = np.full(obj.shape, NONE, np.int32)
    cos = math.cos(math.radians(DISK_ANGLE))
    for r in labels.itertuples():
        m = (obj == r.object) & ok
        if r.primitive == "hexahedron":
            out[m] = SurfacePrimitive.RECTANGLE
        elif r.primitive == "sphere":
            out[m] = SurfacePrimitive.SPHERICAL_CAP
        elif r.primitive == "cylinder" and m.any():
            axis = cylinder_axis(nrm[m], support_normal, r.pose)
            disk = np.abs(nrm[m] @ axis) >= cos
            out[np.flatnonzero(m)] = np.where(disk, SurfacePrimitive.DISK, SurfacePrimitive.CYLINDRICAL_SURFACE)
    return out.reshape(obj.shape).reshape(np.asarray(scan.labels["object_id"]).shape)


def labelled_scan(scene: str, table: pd.DataFrame | None = None,
                  seg_cfg: SegmentationConfig = SegmentationConfig()) -> Scan:
    """An mOSD scene with ground truth in the form the experiments of chapter 6 take.

    ``labels["object_id"]`` numbers the scene's objects that have an object primitive
    ``0..K-1`` (in mOSD's order; ``meta["objects"]`` describes them: ``primitive``,
    ``pose``, ``mosd_object``), ``-1`` elsewhere, ``other`` objects included (they are
    in ``meta["other_objects"]``); ``meta["mosd_object"]`` keeps mOSD's object of
    every point; ``labels["surface_primitive"]`` is :func:`surface_truth` with the
    table plane of ``seg_cfg``'s segmentation. The three unorganized originals come on the
    pixel grid (:func:`repro.data.mosd.load` with ``grid=True``). ``meta["seed"]`` is
    the scene name, which the experiments' tables print as the scene.
    """
    table = shapes() if table is None else table
    rows = table[table.scene == scene].sort_values("object")
    scan = mosd.load(scene, grid=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        seg = segment(scan, seg_cfg)
    mine = object_ids(scan)
    known = set(int(k) for k in np.unique(mine[mine >= 0]))
    unlabelled = known - set(rows.object.astype(int))
    if unlabelled:
        raise ValueError(f"{scene}: object(s) {sorted(unlabelled)} have no shape label in {SHAPES_FILE}")
    classed = rows[rows.primitive != OTHER]
    idx = np.full(mine.shape, -1, np.int32)
    for i, k in enumerate(classed.object):
        idx[mine == k] = i
    truth = surface_truth(scan, classed, seg.plane[:3])
    labels = {**scan.labels, "object_id": idx, "surface_primitive": truth}
    meta = {**scan.meta, "seed": scene, "mosd_object": mine.astype(np.int32),
            "objects": [{"primitive": r.primitive, "pose": r.pose, "mosd_object": int(r.object)}
                        for r in classed.itertuples()],
            "other_objects": [int(k) for k in rows[rows.primitive == OTHER].object]}
    return Scan(points=scan.points, intrinsics=scan.intrinsics, labels=labels, meta=meta)


def found_whole(scan: Scan, object_label: np.ndarray) -> np.ndarray:
    """Per object of ``meta["objects"]``: whether the split found it whole (chapter 2's rule).

    One estimated object must hold at least 80 % of its points, and at most 20 % of that
    estimate may belong to anything else; an object mOSD sees in two parts counts as one.
    """
    from .eval.objects import score_split

    t = score_split(scan.labels["object_id"], object_label, np.all(np.isfinite(scan.points), axis=-1),
                    min_points=1)
    found = dict(zip(t.object, t.found))
    return np.array([bool(found.get(i, False)) for i in range(len(scan.meta["objects"]))])


def _split_of_each(scans, cfg: SegmentationConfig | None = None):
    """``(scan, segmentation, found_whole)`` of every scan, with ``cfg`` (default: the pipeline's segmentation
    settings)."""
    from .pipeline import PipelineConfig

    cfg = cfg or PipelineConfig().segmentation
    for scan in scans:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SegmentationWarning)
            seg = segment(scan, cfg)
        yield scan, seg, found_whole(scan, seg.object_label)


def with_found_whole(objects: pd.DataFrame, scans) -> pd.DataFrame:
    """``objects`` (rows of :func:`repro.approximation_experiment.object_predictions`) with ``found_whole``,
    ``group`` and ``pose`` columns."""
    extra = []
    for scan, seg, whole in _split_of_each(scans):
        for i, d in enumerate(scan.meta["objects"]):
            extra.append({"scene": scan.meta["seed"], "object": i, "found_whole": bool(whole[i]),
                          "group": scan.meta["group"], "pose": d["pose"], "mosd_object": d["mosd_object"]})
    return objects.merge(pd.DataFrame(extra), on=["scene", "object"], how="left")


def segment_groups(pred: pd.DataFrame, scans, seg_cfg: SegmentationConfig | None = None) -> pd.DataFrame:
    """``pred`` (rows of :func:`repro.approximation_experiment.surface_predictions`, or of :func:`surface_rows`
    with ``seg_cfg``, the segmentation they were made with) with the scene ``group`` and ``found_whole``:
    whether the segment's object (the majority mOSD object of its points) was found whole by the split."""
    extra = []
    for scan, seg, whole in _split_of_each(scans, seg_cfg):
        lab, idx = seg.segment_label.ravel(), scan.labels["object_id"].ravel()
        for i in np.unique(lab[lab >= 0]):
            o = idx[lab == i]
            o = o[o >= 0]
            k = int(np.bincount(o).argmax()) if len(o) else -1
            extra.append({"scene": scan.meta["seed"], "segment": int(i), "group": scan.meta["group"],
                          "found_whole": bool(k >= 0 and whole[k])})
    return pred.merge(pd.DataFrame(extra), on=["scene", "segment"], how="left")


def label_counts(table: pd.DataFrame) -> pd.DataFrame:
    """Objects per split and scene group by primitive (the ``other`` column included)."""
    order = {g: i for i, (_, _, g) in enumerate(mosd.GROUPS["test"])}
    c = table.pivot_table(index=["split", "group"], columns="primitive", values="object", aggfunc="count",
                          fill_value=0).reset_index()
    c.columns.name = None
    for k in CLASSES + (OTHER,):
        if k not in c:
            c[k] = 0
    c["objects"] = c[list(CLASSES + (OTHER,))].sum(axis=1)
    c = c.sort_values(["split", "group"], key=lambda s: s.map(order) if s.name == "group" else s)
    return c[["split", "group", "objects", *CLASSES, OTHER]].reset_index(drop=True)


# ----------------------------------------------------------------------------- scoring

RULE_CHECK_FILE = "surface_rule_check.csv"
"""Segments of the learn split whose surface primitive we judged by eye, beside the rule's answer."""

EYE_LABELS = tuple(p.label for p in SurfacePrimitive) + ("several",)
"""What the eye can say of a segment: one surface primitive, or ``several`` (it spans several surfaces)."""


def rule_check(table: pd.DataFrame | None = None, path=None) -> pd.DataFrame:
    """The eye check of the surface rule, with the rule's answer recomputed now (``rule_now``).

    Each row of :data:`RULE_CHECK_FILE` names a segment by a pixel inside it (``scene,
    row, col``: the segment of the default segmentation holding that pixel) and says
    what the rule gave when we looked (``rule``) and what we saw (``eye``: a surface
    primitive, or ``several`` where the segment spans several surfaces, e.g. two faces
    of a box that step 2 joined). ``rule_now`` differing from ``rule`` means the rule or
    the segmentation changed since, and the check must be made again.
    """
    from .data.segments import label_segments

    table = shapes() if table is None else table
    f = mosd.data_folder() / RULE_CHECK_FILE if path is None else path
    check = pd.read_csv(f, keep_default_na=False)
    bad = check[~check.eye.isin(EYE_LABELS)]
    if len(bad):
        raise LabelError(f"{f}: eye label {bad.eye.iloc[0]!r} is none of {list(EYE_LABELS)}")
    now = []
    for scene, rows in check.groupby("scene", sort=False):
        scan = labelled_scan(scene, table)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SegmentationWarning)
            seg = segment(scan)
        lab = seg.segment_label
        for r in rows.itertuples():
            i = int(lab[r.row, r.col])
            t = label_segments(lab, scan.labels["surface_primitive"], np.array([i]))[0][0] if i >= 0 else NONE
            now.append((r.Index, SurfacePrimitive(int(t)).label if t >= 0 else ""))
    idx, labels = zip(*now) if now else ((), ())
    check["rule_now"] = pd.Series(labels, index=list(idx))
    return check


def group_table(objects: pd.DataFrame, methods, names=None) -> pd.DataFrame:
    """Per scene group (and overall): labelled objects, the share the split found whole, each method's rate."""
    order = [g for _, _, g in mosd.GROUPS["test"]]
    names = names or {}
    rows = []
    for g in [g for g in order if g in set(objects.group)] + ["all"]:
        t = objects if g == "all" else objects[objects.group == g]
        row = {"group": g, "objects": len(t), "found whole": float(t.found_whole.mean())}
        for m in methods:
            row[names.get(m, m)] = float((t[m] == t.truth).mean())
        rows.append(row)
    return pd.DataFrame(rows)


STEP2_ANGLES = (5.0, 10.0, 15.0, 20.0)
"""Step 2's boundary angles (degrees) that :func:`step2_sweep` tries on the learn split; 20 is chapter 2's."""


def step2_sweep(scans, net, angles=STEP2_ANGLES, base: SegmentationConfig = SegmentationConfig()) -> pd.DataFrame:
    """The proposed method with ``net`` on ``scans`` for each boundary angle of step 2 (the learn split's choice).

    One row per angle: ``boundary_angle``, ``segments`` (with a surface primitive) and
    ``segments_right``, ``objects`` (with a primitive) and ``objects_right``, the object
    split and everything else as in ``base``. Step 2 joins neighbouring step-1 segments whose
    normals agree within the angle across most of their boundary (chapter 2).
    """
    import dataclasses

    from .pipeline import PipelineConfig

    rows = []
    truth = [d["primitive"] for s in scans for d in s.meta["objects"]]
    for a in angles:
        cfg = dataclasses.replace(base, boundary_angle=float(a))
        surf = surface_rows(scans, net, cfg)
        objs = proposed_object_labels(scans, net, PipelineConfig(segmentation=cfg))
        rows.append({"boundary_angle": float(a), "segments": len(surf),
                     "segments_right": int((surf["proposed"] == surf.truth).sum()), "objects": len(truth),
                     "objects_right": int(sum(p == t for p, t in zip(objs, truth)))})
    return pd.DataFrame(rows)


def choose_step2_angle(sweep: pd.DataFrame, slack: float = 0.05) -> float:
    """The largest angle of :func:`step2_sweep`'s table (the nearest to chapter 2's) that names within
    ``slack`` of the objects (rounded, at least one) as many right as the best angle does.

    Angles that tie within a few objects are the same to the data: another CPU's network names
    up to 6 of 97 real objects differently (:mod:`repro.regress`). Taking the largest of them
    changes chapter 2's setting least, and the choice does not flip with the machine.

    >>> choose_step2_angle(pd.DataFrame({"boundary_angle": [5.0, 10.0, 20.0], "segments": [10, 8, 4],
    ...                                  "segments_right": [7, 6, 2], "objects": [97] * 3,
    ...                                  "objects_right": [90, 86, 47]}))
    10.0
    """
    allowed = max(1, round(slack * float(sweep.objects.max())))
    ok = sweep[sweep.objects_right >= sweep.objects_right.max() - allowed]
    return float(ok.boundary_angle.max())


def step2_rates(sweep: pd.DataFrame) -> pd.DataFrame:
    """:func:`step2_sweep`'s table in rows of ``boundary_angle, scored, n, successes, rate`` (``scored``:
    ``segments`` or ``objects``), as the result tables give rates."""
    rows = [{"boundary_angle": r.boundary_angle, "scored": what, "n": int(getattr(r, what)),
             "successes": int(getattr(r, f"{what}_right")),
             "rate": getattr(r, f"{what}_right") / max(getattr(r, what), 1)}
            for r in sweep.itertuples() for what in ("segments", "objects")]
    return pd.DataFrame(rows)


def voted_object_labels(scans, net, end_to_end_net, round_exponent: float, cfg=None) -> pd.DataFrame:
    """Per true object (rows as in :func:`proposed_object_labels`), three answers on the same segmentation and
    their :func:`repro.fusion.majority`.

    Columns ``proposed`` (the proposed method with ``net``), ``end-to-end`` (end-to-end 3D
    ShapeNets, ``end_to_end_net``), ``superquadric`` (the superquadric peer with threshold
    ``round_exponent``) and ``vote``; ``""`` where a method gives no answer. ``cfg`` is the
    :class:`repro.pipeline.PipelineConfig` (default: the paper's method, Euclidean clustering).
    """
    from .baselines import end_to_end, superquadric
    from .eval.matching import estimate_of_each_object
    from .pipeline import PipelineConfig, approximate
    from .voxel import VoxelConfig

    cfg = cfg or PipelineConfig()
    scans = list(scans)
    results = [approximate(scan, net, cfg) for scan in scans]
    rows = []
    for scan, res, sq in zip(scans, results,
                             superquadric.exponents_of_segmentations(scans, [r.segmentation for r in results])):
        proposed = {o.object_label: o.primitive.label for o in res.objects}
        e2e = {k: ObjectPrimitive(v).label
               for k, v in end_to_end.classify(end_to_end_net, scan, res.segmentation, cfg.voxel).items()}
        matched = estimate_of_each_object(scan.labels["object_id"], res.segmentation.object_label,
                                          len(scan.meta["objects"]))
        for m in (int(m) for m in matched):
            row = {"proposed": proposed.get(m, ""), "end-to-end": e2e.get(m, ""),
                   "superquadric": superquadric.name_of(sq.get(m), round_exponent)}
            rows.append({**row, "vote": fusion.majority(*row.values())})
    return pd.DataFrame(rows, columns=["proposed", "end-to-end", "superquadric", "vote"])
