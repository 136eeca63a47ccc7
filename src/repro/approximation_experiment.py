"""The approximation experiment (paper Sec. 4.1-4.2, Figures 7 and 8): methods scored on the test scenes.

A surface-level method is a callable ``(points, normals) -> SurfacePrimitive`` for one
segment, or, for the proposed method, the network applied to all segments of a scan. The
success of a segment: its predicted surface primitive equals the majority ground truth
of its points (segments of at least ``min_points`` points, from the step-2
segmentation, as the pipeline classifies them).
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from . import network, paper
from .baselines import efficient_ransac, ransac, superquadric
from .data.segments import label_segments
from .eval.matching import estimate_of_each_object
from .eval.rates import paired_comparison, rate_row  # noqa: F401  (paired_comparison: part of the experiment's API)
from .primitives import SurfacePrimitive
from .segmentation import SegmentationConfig, SegmentationWarning, segment

CGAL_METHOD = "Efficient RANSAC (CGAL)"
"""Column and method name of the CGAL peer in Figures 7 and 8."""

SUPERQUADRIC_METHOD = "superquadric (least squares)"
"""Column and method name of the superquadric peer in Figure 8 (:mod:`repro.baselines.superquadric`)."""

RANSAC_VARIANTS = {"RANSAC, inlier count alone": ransac.RansacConfig(angle=90.0, prefer_simpler=1.0)}
"""Our RANSAC baseline without its two safeguards: the plain form of the method.

``angle = 90``: any normal supports a model, only the distance counts; ``prefer_simpler
= 1``: the plane (then the cylinder) wins only on a tie, so the model with most inliers
names the surface. Chapter 6 shows how much of the baseline's rate the safeguards
are worth; Figure 7 keeps the full baseline.
"""


def _label(x) -> str:
    return "" if x is None else x.label


def surface_predictions(scans, net, seg_cfg: SegmentationConfig = SegmentationConfig(), min_points: int = 30,
                        ransac_cfg: ransac.RansacConfig = ransac.RansacConfig(), progress: bool = True,
                        cgal: bool = True, ransac_variants: dict | None = None,
                        workers: int | None = None) -> pd.DataFrame:
    """One row per segment of every scan: truth and the surface primitive of each method.

    Methods: ``proposed`` (the network), ``RANSAC`` (our baseline) and, unless ``cgal`` is
    false, ``Efficient RANSAC (CGAL)`` (:mod:`repro.baselines.efficient_ransac`; an empty
    string where it detects nothing). ``ransac_variants`` maps further column names to
    :class:`~repro.baselines.ransac.RansacConfig` s (e.g. :data:`RANSAC_VARIANTS`), each
    run on the same segments with its own generator seeded like the baseline's.

    The segmentation, the network and CGAL run here; our RANSAC of each scan runs in
    ``workers`` processes (default :func:`repro.workers.default_workers`), its
    generators seeded from the scan's position in ``scans``, so the table is the same for
    any number of workers.
    """
    from .progress import bar
    from .workers import imap

    variants = dict(ransac_variants or {})
    rows, jobs = [], []
    for k, scan in enumerate(scans):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SegmentationWarning)
            seg = segment(scan, seg_cfg)
        lab = seg.segment_label.ravel()
        pts = scan.points.reshape(-1, 3).astype(np.float64)
        nrm = seg.normals.reshape(-1, 3)
        ids, proba = network.segment_likelihoods(net, pts, lab, min_points=min_points)
        truth, purity = label_segments(lab, scan.labels["surface_primitive"], ids)
        segments = []
        for i, t, pur, pr in zip(ids, truth, purity, proba):
            if t < 0:
                continue
            m = lab == i
            rows.append({"scene": scan.meta.get("seed", k), "segment": int(i), "points": int(m.sum()),
                         "purity": float(pur), "truth": SurfacePrimitive(int(t)).label,
                         "proposed": SurfacePrimitive(int(np.argmax(pr))).label})
            segments.append((pts[m], nrm[m]))
        jobs.append((k, segments, ransac_cfg, variants))
    labels = []
    done = imap(_ransac_of_scene, jobs, workers)
    for (_, segments, _, _), scene in zip(jobs, bar(done, total=len(jobs), desc="surface methods",
                                                    enabled=progress, mininterval=5.0)):
        if cgal:        # here, in the order of the segments: CGAL draws from its own generator
            for row, (p, n) in zip(scene, segments):
                row[CGAL_METHOD] = _label(efficient_ransac.classify_segment(p, n))
        labels += scene
    return pd.DataFrame([{**row, **more} for row, more in zip(rows, labels)])


def _ransac_of_scene(job) -> list[dict]:
    """Our RANSAC's labels (and its variants') of one scan's segments: a job of :func:`surface_predictions`."""
    k, segments, ransac_cfg, variants = job
    rng = np.random.default_rng(ransac_cfg.seed + k)
    variant_rngs = {name: np.random.default_rng(c.seed + k) for name, c in variants.items()}
    out = []
    for pts, nrm in segments:
        row = {"RANSAC": ransac.classify_segment(pts, nrm, ransac_cfg, rng).label}
        for name, c in variants.items():
            row[name] = ransac.classify_segment(pts, nrm, c, variant_rngs[name]).label
        out.append(row)
    return out


def success_table(pred: pd.DataFrame, methods, reference: dict = paper.FIG7_SURFACE_PRIMITIVE, classes=None,
                  proposed_label: str = "proposed (3D ShapeNets surfaces)") -> pd.DataFrame:
    """``method, n, successes, rate, ci_low, ci_high, paper_rate`` (+ per-class rates) per method.

    ``pred`` has a ``truth`` column and one column of predicted class names per method
    (an empty string: no answer, a failure); ``reference`` holds the paper's rates
    (:mod:`repro.paper`); ``classes`` are the class names (default: the surface
    primitives). The proposed method's row is labelled ``proposed_label``.
    """
    names = classes or [s.label for s in SurfacePrimitive]
    rows = []
    for m in methods:
        ok = pred[m] == pred.truth
        # per class: the share of that class's items the method got right (no answer = wrong,
        # as in the overall rate); NaN for a class the test set does not hold
        per_class = {f"rate_{n.replace(' ', '_')}": float(ok[pred.truth == n].mean()) if (pred.truth == n).any()
                     else np.nan for n in names}
        rows.append({"method": proposed_label if m == "proposed" else m, "n": len(pred),
                     **rate_row(int(ok.sum()), len(pred)), "paper_rate": reference.get(m, np.nan), **per_class})
    return pd.DataFrame(rows)


def object_predictions(scans, net, end_to_end_net, curvature_clf, progress: bool = True,
                       superquadric_threshold: float | None = None) -> pd.DataFrame:
    """One row per true object: its primitive and the proposed, curvature, CGAL and end-to-end predictions.

    All methods use the same segmentation (support removal and object split); an
    object a method gives no answer for counts as a failure. With a
    ``superquadric_threshold`` (:func:`repro.baselines.superquadric.choose_threshold`)
    the superquadric peer is scored too (column :data:`SUPERQUADRIC_METHOD`).
    """
    from .progress import bar

    from .baselines import curvature, end_to_end
    from .pipeline import approximate
    from .primitives import ObjectPrimitive
    from .voxel import VoxelConfig

    scans = list(scans)
    results = [approximate(scan, net) for scan in bar(scans, desc="object methods", enabled=progress, mininterval=5.0)]
    sq_all = ([{o: superquadric.name_of(e, superquadric_threshold) for o, e in found.items()}
               for found in superquadric.exponents_of_segmentations(scans, [r.segmentation for r in results])]
              if superquadric_threshold is not None else [{} for _ in scans])   # its fits in worker processes
    rows = []
    for scan, res, sq in zip(scans, results, sq_all):
        seg = res.segmentation
        proposed = {o.object_label: o.primitive.label for o in res.objects}
        curv = {k: v.label for k, v in curvature.classify(scan, seg, curvature_clf).items()}
        e2e = {k: ObjectPrimitive(v).label for k, v in end_to_end.classify(end_to_end_net, scan, seg, VoxelConfig()).items()}
        pts = scan.points.reshape(-1, 3).astype(np.float64)
        nrm, olab = seg.normals.reshape(-1, 3), seg.object_label.ravel()
        peer = {o: _label(efficient_ransac.classify_object(pts[olab == o], nrm[olab == o]))
                for o in range(seg.n_objects)}
        matched = estimate_of_each_object(scan.labels["object_id"], seg.object_label, len(scan.meta["objects"]))
        for i, d in enumerate(scan.meta["objects"]):
            found = int(matched[i])
            rows.append({"scene": scan.meta.get("seed", -1), "object": i, "truth": d["primitive"],
                         "proposed": proposed.get(found, ""), "curvature": curv.get(found, ""),
                         "end-to-end 3D ShapeNets": e2e.get(found, ""), CGAL_METHOD: peer.get(found, ""),
                         **({SUPERQUADRIC_METHOD: sq.get(found, "")} if superquadric_threshold is not None else {})})
    return pd.DataFrame(rows)


def object_success_table(pred: pd.DataFrame, methods, reference: dict = paper.FIG8_OBJECT_PRIMITIVE) -> pd.DataFrame:
    """:func:`success_table` over object primitives (Figure 8; the paper gives no rate for the curvature method)."""
    from .primitives import ObjectPrimitive

    return success_table(pred, methods, reference, [o.label for o in ObjectPrimitive], "proposed (surfaces + fusion)")


def proposed_scores(scans, net, seg_cfg: SegmentationConfig = SegmentationConfig(), min_points: int = 30,
                    vox_cfg=None) -> dict:
    """Surface- and object-primitive success of the proposed method alone (the ablations of chapter 6).

    ``vox_cfg`` must be the voxel grid the network was trained on (default: the
    standard grid of ``net.n`` voxels, 3 of padding).

    Surfaces: every segment of at least ``min_points`` points with ground truth, as in
    :func:`surface_predictions`. Objects: every true object, matched to the estimated
    object holding most of its pixels, as in :func:`object_predictions`; an object the
    method gives no answer for counts as a failure.
    """
    from .pipeline import PipelineConfig, approximate
    from .primitives import ObjectPrimitive
    from .voxel import VoxelConfig

    vox_cfg = vox_cfg or VoxelConfig(n=net.n)
    if vox_cfg.n != net.n:
        raise ValueError(f"the network takes {net.n}^3 grids, the voxel configuration makes {vox_cfg.n}^3")
    pcfg = PipelineConfig(segmentation=seg_cfg, voxel=vox_cfg, min_segment_points=min_points)
    s_ok = s_n = o_ok = o_n = 0
    for scan in scans:
        res = approximate(scan, net, pcfg)
        seg = res.segmentation
        lab = seg.segment_label.ravel()
        for o in res.objects:
            for d in o.segments:
                m = lab == d["segment"]
                truth = scan.labels["surface_primitive"].ravel()[m]
                truth = truth[truth >= 0]
                if not len(truth):
                    continue
                s_n += 1
                pred = int(np.argmax([d["likelihoods"][s.label] for s in SurfacePrimitive]))
                s_ok += int(pred == np.bincount(truth).argmax())
        found = {o.object_label: o.primitive for o in res.objects}
        matched = estimate_of_each_object(scan.labels["object_id"], seg.object_label, len(scan.meta["objects"]))
        for i, d in enumerate(scan.meta["objects"]):
            o_n += 1
            p = found.get(int(matched[i])) if matched[i] >= 0 else None
            o_ok += int(p is not None and p == ObjectPrimitive[d["primitive"].upper()])
    return {"segments": s_n, "surface_rate": s_ok / s_n if s_n else np.nan,
            "objects": o_n, "object_rate": o_ok / o_n if o_n else np.nan}


def surface_rows(scans, net, seg_cfg: SegmentationConfig = SegmentationConfig(), min_points: int = 30,
                 method: str = "proposed") -> pd.DataFrame:
    """The network's surface primitive of every segment with ground truth under ``seg_cfg``.

    Columns ``scene, segment, truth`` and ``method``, as the rows of
    :func:`surface_predictions` (without the baselines), so that a
    segmentation other than the default one can be scored on its own segments.
    """
    from . import network
    from .data.segments import label_segments

    rows = []
    for scan in scans:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SegmentationWarning)
            seg = segment(scan, seg_cfg)
        lab = seg.segment_label.ravel()
        ids, proba = network.segment_likelihoods(net, scan.points.reshape(-1, 3).astype(np.float64), lab,
                                                 min_points=min_points)
        truth, _ = label_segments(lab, scan.labels["surface_primitive"], ids)
        rows += [{"scene": scan.meta["seed"], "segment": int(i), "truth": SurfacePrimitive(int(t)).label,
                  method: SurfacePrimitive(int(np.argmax(p))).label}
                 for i, t, p in zip(ids, truth, proba) if t >= 0]
    return pd.DataFrame(rows, columns=["scene", "segment", "truth", method])


def proposed_labels(scans, net, seg_cfg: SegmentationConfig = SegmentationConfig(), min_points: int = 30) -> list:
    """The network's surface primitive of every segment with ground truth, in the rows' order of
    :func:`surface_predictions` (to score another network on the same
    segments): :func:`surface_rows`' answers alone."""
    return list(surface_rows(scans, net, seg_cfg, min_points)["proposed"])


def proposed_object_labels(scans, net, cfg=None) -> list:
    """The proposed method's object primitive of every true object with ``net`` as its surface network, in the
    rows' order of :func:`object_predictions` (``""``: no answer).

    ``cfg`` is the :class:`repro.pipeline.PipelineConfig` (default: the paper's method, Euclidean clustering).
    """
    from .pipeline import PipelineConfig, approximate

    cfg = cfg or PipelineConfig()
    out = []
    for scan in scans:
        res = approximate(scan, net, cfg)
        found = {o.object_label: o.primitive.label for o in res.objects}
        matched = estimate_of_each_object(scan.labels["object_id"], res.segmentation.object_label,
                                          len(scan.meta["objects"]))
        out += [found.get(int(m), "") for m in matched]
    return out
