"""From a scan to object primitives, fitted shapes and grasps: ``approximate(scan)``.

Stages (each its own module): :mod:`~repro.segmentation` -> :mod:`~repro.voxel` and
:mod:`~repro.network` (surface likelihoods) -> :mod:`~repro.fusion` (object primitive) ->
:mod:`~repro.fitting` (size and pose) -> :mod:`~repro.grasp` (the paper's rules).
"""

from __future__ import annotations

import dataclasses
import json
import time
import warnings
from pathlib import Path

import numpy as np

from . import fusion, grasp, network
from .fitting import Fit, FitError, fit_primitive
from .cache import write_atomic
from .io import Scan, load_scan
from .primitives import ObjectPrimitive, SurfacePrimitive
from .segmentation import SegmentationConfig, SegmentationWarning, segment
from .voxel import VoxelConfig


@dataclasses.dataclass(frozen=True)
class PipelineConfig:
    """Settings of every stage (defaults: the values chosen in chapters 2 to 5)."""

    segmentation: SegmentationConfig = SegmentationConfig()
    voxel: VoxelConfig = VoxelConfig()
    min_segment_points: int = 30
    fusion: str = "weighted_sum"
    grasp: grasp.GraspConfig = grasp.GraspConfig()

    def __post_init__(self) -> None:
        if self.fusion not in fusion.METHODS:
            raise ValueError(f"unknown fusion method {self.fusion!r}; expected one of {fusion.METHODS}")


@dataclasses.dataclass(eq=False)
class ObjectEstimate:
    """What the method says about one object."""

    object_label: int
    primitive: ObjectPrimitive
    surface_scores: np.ndarray
    likelihoods: dict
    fit: Fit | None
    points: int
    segments: list
    grasps: list
    note: str = ""
    grasp_fit: Fit | None = None
    """The shape the grasps were made for where it is not ``fit`` (the box fallback of
    :class:`repro.grasp.GraspConfig`); None: ``fit``."""

    def to_dict(self) -> dict:
        """The JSON layout of ``repro approximate``."""
        center = self.fit.center if self.fit is not None else np.full(3, np.nan)
        return {"object_label": int(self.object_label), "primitive": ObjectPrimitive(self.primitive).label,
                "likelihoods": {k: round(float(v), 6) for k, v in self.likelihoods.items()},
                "surface_scores": {s.label: round(float(x), 6) for s, x in zip(SurfacePrimitive, self.surface_scores)},
                "center": [float(x) for x in center], "fit": self.fit.to_dict() if self.fit is not None else None,
                "points": int(self.points), "segments": self.segments,
                "grasps": [g.to_dict() for g in self.grasps], "note": self.note,
                **({"grasps_from": self.grasp_fit.to_dict()} if self.grasp_fit is not None else {})}


@dataclasses.dataclass(eq=False)
class Approximation:
    """Result of :func:`approximate` for one scan."""

    objects: list
    segmentation: object
    timings: dict
    object_split: str = "euclidean"
    grasp_additions: list = dataclasses.field(default_factory=list)
    """Our additions to the paper's grasp rules that made the grasps (:meth:`GraspConfig.additions`)."""
    boundary_angle: float | None = None
    """Step 2's boundary angle (degrees) of the segmentation that made the segments; None: step 2 skipped."""
    support_band: float | None = None
    """The desk's band (metres) of that segmentation: points this close to the support plane are the desk."""

    def to_dict(self) -> dict:
        """``{"objects": [...]}`` plus the support plane, the object split, step 2's boundary angle, the
        desk's band and the grasp additions used, timings and warnings."""
        plane = self.segmentation.plane
        return {"objects": [o.to_dict() for o in self.objects],
                "support_plane": None if plane is None else [float(x) for x in plane],
                "object_split": self.object_split,
                "boundary_angle": self.boundary_angle,
                "support_band": self.support_band,
                "grasp_additions": list(self.grasp_additions),
                "warnings": list(self.segmentation.warnings),
                "timings_ms": {k: round(1e3 * v, 2) for k, v in self.timings.items()}}


class NoTrainedModel(FileNotFoundError):
    """No trained surface network is cached and training was not asked for."""


TRAIN_MINUTES = "about 7 minutes on 2 cores"
"""How long ``repro train`` takes from nothing (chapter 3's protocol: scans, segments, training)."""


def default_model(train: bool = False):
    """The network of chapter 3, as cached by ``repro train`` (or notebook 03).

    Parameters
    ----------
    train : bool
        Train it now when it is not cached (minutes). By default a missing network is an
        error, so nothing trains without being asked to.

    Raises
    ------
    NoTrainedModel
        No cached network and ``train`` is false.
    """
    from .training import model_file, train_or_load

    if not train and not model_file().is_file():
        raise NoTrainedModel(f"no trained network in {model_file().parent}: run `repro train` first "
                             f"({TRAIN_MINUTES}), or pass --model FILE")
    net, _, _ = train_or_load(progress=True)
    return net


def approximate(scan: Scan, net=None, cfg: PipelineConfig = PipelineConfig()) -> Approximation:
    """Object primitives, fitted shapes and ranked grasps of every object in ``scan``.

    Parameters
    ----------
    scan : Scan
        Organized or unorganized, simulated or real (any support height and tilt).
    net : ShapeNets3D, optional
        The surface classifier (default: the cached one of :func:`default_model`; none
        is trained here).
    cfg : PipelineConfig

    Raises
    ------
    repro.segmentation.SegmentationError
        No valid point or no support plane.
    NoTrainedModel
        ``net`` is not given and no trained network is cached.
    """
    net = net if net is not None else default_model()
    with _one_blas_thread():
        return _approximate(scan, net, cfg)


_BLAS = None


def _one_blas_thread():
    """Context in which numpy's BLAS runs on one thread.

    OpenBLAS worker threads busy-wait for a while after each call; on two cores they
    competed with torch's threads for the network stage that follows segmentation
    (about 30 ms of a frame). Our matrix products are small, so one thread loses nothing.
    """
    global _BLAS
    from threadpoolctl import ThreadpoolController

    if _BLAS is None:
        _BLAS = ThreadpoolController()
    return _BLAS.limit(limits=1, user_api="blas")


def _approximate(scan: Scan, net, cfg: PipelineConfig) -> Approximation:
    timings: dict = {}
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        seg = segment(scan, cfg.segmentation, timings=timings)
    t = time.perf_counter()
    timings["segmentation"] = t - t0
    pts = scan.points.reshape(-1, 3).astype(np.float64)
    nrm = seg.normals.reshape(-1, 3)
    lab = seg.segment_label.ravel()
    obj = seg.object_label.ravel()
    ids, proba = network.segment_likelihoods(net, pts, lab, cfg.voxel, cfg.min_segment_points)
    timings["network"] = time.perf_counter() - t
    counts = np.bincount(lab[lab >= 0]) if (lab >= 0).any() else np.zeros(0, int)
    # object of each segment: segments never cross objects, so any one pixel tells
    owner = np.full(len(counts), -1, np.int64)
    owner[lab[lab >= 0]] = obj[lab >= 0]
    seg_owner = owner[ids] if len(ids) else np.zeros(0, np.int64)
    order = np.argsort(obj, kind="stable")            # pixels grouped by object, once
    starts = np.searchsorted(obj[order], np.arange(seg.n_objects + 1))
    objects, t_fit, t_grasp = [], 0.0, 0.0
    for o in range(seg.n_objects):
        rows = np.flatnonzero(seg_owner == o)
        m = order[starts[o]:starts[o + 1]]
        if not len(rows):
            continue                       # no segment large enough to classify
        L, w = proba[rows], counts[ids[rows]]
        prim, _, scores = fusion.object_primitive(L, w, cfg.fusion)
        t1 = time.perf_counter()
        note, fit, gr = "", None, []
        try:
            fit = fit_primitive(prim, pts[m], seg.plane, nrm[m])
        except FitError as e:
            note = f"fit failed: {e}"
        t2 = time.perf_counter()
        gfit = None
        if fit is not None:
            gr = grasp.grasps(fit, seg.plane, pts[m], cfg.grasp)
            if cfg.grasp.box_fallback and not any(g.feasible for g in gr):
                gfit, gr = _box_fallback(pts[m], nrm[m], seg.plane, cfg.grasp, gr)
            if cfg.grasp.points_fallback:
                boxed = prim == ObjectPrimitive.HEXAHEDRON or gfit is not None     # the box's grasps are in gr
                gr = gr + _points_fallback(pts[m], nrm[m], seg.plane, cfg.grasp, with_box=not boxed)
        t3 = time.perf_counter()
        t_fit, t_grasp = t_fit + t2 - t1, t_grasp + t3 - t2
        segments = [{"segment": int(ids[k]), "points": int(counts[ids[k]]),
                     "likelihoods": {s.label: round(float(p), 6) for s, p in zip(SurfacePrimitive, proba[k])}}
                    for k in rows]
        objects.append(ObjectEstimate(o, prim, scores, fusion.object_likelihoods(L, w), fit, int(len(m)),
                                      segments, gr, note, gfit))
    timings["fitting"], timings["grasps"] = t_fit, t_grasp
    timings["total"] = time.perf_counter() - t0
    return Approximation(objects, seg, timings, cfg.segmentation.object_split, cfg.grasp.additions(),
                         cfg.segmentation.boundary_angle if cfg.segmentation.step2 else None,
                         cfg.segmentation.plane_distance)


def _box_fallback(points, normals, plane, cfg: grasp.GraspConfig, grasps: list) -> tuple:
    """``(box fit, its grasps)`` where a hexahedron fitted to the object's points offers a grasp
    inside the opening, else ``(None, grasps)`` unchanged (the box fallback of
    :class:`repro.grasp.GraspConfig`)."""
    box = _fitted_box(points, normals, plane)
    if box is None:
        return None, grasps
    boxed = grasp.grasps(box, plane, points, cfg)
    return (box, boxed) if any(g.feasible for g in boxed) else (None, grasps)


def _points_fallback(points, normals, plane, cfg: grasp.GraspConfig, with_box: bool = True) -> list:
    """The candidates ``cfg.points_fallback`` appends (:func:`repro.grasp.fallback_grasps`):
    the box's grasps (``with_box``, where a box fits) and the slab grasps of the points."""
    return grasp.fallback_grasps(_fitted_box(points, normals, plane) if with_box else None, points, plane, cfg)


def _fitted_box(points, normals, plane) -> Fit | None:
    """The hexahedron fitted to an object's points (chapter 4's fit), or None where none fits."""
    try:
        return fit_primitive(ObjectPrimitive.HEXAHEDRON, points, plane, normals)
    except FitError:
        return None


def write_json(result: Approximation, path) -> Path:
    """Write :meth:`Approximation.to_dict` atomically as JSON."""
    path = Path(path)

    def write(tmp):
        Path(tmp).write_text(json.dumps(result.to_dict(), indent=1))

    write_atomic(path, write)
    return path


def approximate_file(path, net=None, cfg: PipelineConfig = PipelineConfig()) -> Approximation:
    """:func:`approximate` on a scan file (``.npz``, ``.pcd`` or ``.ply``)."""
    return approximate(load_scan(path), net, cfg)


class Pipeline:
    """The whole method kept warm for frame after frame (a live sensor, a folder of scans).

    :func:`approximate` without a network loads the cached one from disk on every call,
    and the first call in a process also loads the segmentation's compiled stages and
    sets up torch's kernels (about a second). A ``Pipeline`` does all of that once, when it
    is made, and then only the work of each frame is left. Its results are those of
    :func:`approximate` with the same network and configuration.

    Parameters
    ----------
    net : ShapeNets3D, optional
        The surface classifier (default: the cached network of :func:`default_model`).
    cfg : PipelineConfig
    warm_up : bool
        Run the method once on a small simulated scan now, so that the first real frame
        costs what every later one does.

    Raises
    ------
    NoTrainedModel
        ``net`` is not given and no trained network is cached.

    Examples
    --------
    A folder of scans, the network loaded once::

        pipe = Pipeline()
        for result in pipe.frames(sorted(Path("scans").glob("*.pcd"))):
            print([o.primitive.label for o in result.objects])
    """

    def __init__(self, net=None, cfg: PipelineConfig = PipelineConfig(), warm_up: bool = True) -> None:
        self.net = net if net is not None else default_model()
        self.cfg = cfg
        if warm_up:
            from .scene import SceneConfig, simulate

            self(simulate(0, SceneConfig(n_objects=2)))

    def __call__(self, scan: Scan) -> Approximation:
        """:func:`approximate` of one scan, with this pipeline's network and configuration."""
        return approximate(scan, self.net, self.cfg)

    def file(self, path) -> Approximation:
        """The approximation of a scan file (``.npz``, ``.pcd`` or ``.ply``; :func:`repro.io.load_scan`)."""
        return self(load_scan(path))

    def frames(self, scans):
        """Yield the approximation of every scan of the iterable ``scans`` (scans or file paths), in order."""
        for scan in scans:
            yield self(scan) if isinstance(scan, Scan) else self.file(scan)
