"""A superquadric peer for Figure 8: one superquadric fitted to each object's points, its shape exponents naming
the object primitive.

Not in the paper: a peer that a robotics user would reach for today. A superquadric
(Barr 1981) in its own frame is the surface

.. math:: F(x, y, z) = \\left(|x/a_1|^{2/\\varepsilon_2} + |y/a_2|^{2/\\varepsilon_2}\\right)^{\\varepsilon_2/\\varepsilon_1}
          + |z/a_3|^{2/\\varepsilon_1} = 1,

with half-sizes :math:`a_i` and two shape exponents: :math:`\\varepsilon_2` shapes the
cross-section across the frame's z-axis (near 0 a square, 1 a circle), :math:`\\varepsilon_1`
the profile along it. Near ``(0, 0)`` it is a box, ``(0, 1)`` a cylinder along z,
``(1, 1)`` a sphere. We fit it by the classic least squares of Solina and Bajcsy (1990,
IEEE TPAMI 12(2)): minimize :math:`\\sum_i a_1 a_2 a_3 (F(p_i)^{\\varepsilon_1} - 1)^2`
over size, exponents, centre and rotation (scipy's trust-region least squares), started
from the points' principal axes with each of them in turn as the z-axis, keeping the
best fit. A single depth view sees one side only; the start puts the centre behind the
visible surface, as seen from the camera, by half the object's visible width.

The object primitive follows from how many of the two exponents are *round* (above
:attr:`SuperquadricConfig.round_exponent`): none a hexahedron, one a cylinder, both a
sphere. The threshold is learnt (:func:`choose_threshold`) on training objects: chapter
6's simulated training scenes, chapter 9's learn split, never the test scenes.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from ..primitives import ObjectPrimitive


@dataclasses.dataclass(frozen=True)
class SuperquadricConfig:
    """Settings of the fit (our choices; the paper has no superquadric).

    Attributes
    ----------
    max_points : int
        Points an object is thinned to (at random, with ``seed``) before the fit.
    min_points : int
        Fewer points: no fit, no answer.
    round_exponent : float
        An exponent above it counts as round (:func:`classify`); set by :func:`choose_threshold`.
    max_evaluations : int
        Residual evaluations of each of the three starts' least squares.
    exponent_bounds : tuple of float
        The exponents' range (outside it the surface is no longer convex).
    seed : int
        Generator of the thinning.
    """

    max_points: int = 300
    min_points: int = 30
    round_exponent: float = 0.5
    max_evaluations: int = 60
    exponent_bounds: tuple = (0.1, 1.9)
    seed: int = 0


@dataclasses.dataclass(frozen=True)
class Superquadric:
    """A fitted superquadric: half-sizes ``size`` (m), ``exponents`` ``(e1, e2)``, ``centre`` (m), ``rotation``
    (3 x 3, columns the frame's axes; its third column the axis of ``e1``) and ``cost`` (mean squared residual)."""

    size: np.ndarray
    exponents: np.ndarray
    centre: np.ndarray
    rotation: np.ndarray
    cost: float


@numba.njit(cache=True)
def _rodrigues(r):  # pragma: no cover - compiled
    """The rotation matrix of a rotation vector."""
    t = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    m = np.eye(3)
    if t < 1e-12:
        return m
    k = r / t
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return m + math.sin(t) * kx + (1.0 - math.cos(t)) * (kx @ kx)


@numba.njit(cache=True)
def _residuals(x, pts, base):  # pragma: no cover - compiled
    """Solina and Bajcsy's residual ``sqrt(a1 a2 a3) (F^e1 - 1)`` of every point, for parameters ``x``
    (half-sizes, exponents, centre, rotation vector relative to ``base``)."""
    a0, a1, a2, e1, e2 = x[0], x[1], x[2], x[3], x[4]
    rot = base @ _rodrigues(x[8:11])
    scale = math.sqrt(a0 * a1 * a2)
    out = np.empty(len(pts))
    for i in range(len(pts)):
        d0, d1, d2 = pts[i, 0] - x[5], pts[i, 1] - x[6], pts[i, 2] - x[7]
        lx = abs(d0 * rot[0, 0] + d1 * rot[1, 0] + d2 * rot[2, 0]) / a0 + 1e-12
        ly = abs(d0 * rot[0, 1] + d1 * rot[1, 1] + d2 * rot[2, 1]) / a1 + 1e-12
        lz = abs(d0 * rot[0, 2] + d1 * rot[1, 2] + d2 * rot[2, 2]) / a2 + 1e-12
        f = (lx ** (2.0 / e2) + ly ** (2.0 / e2)) ** (e2 / e1) + lz ** (2.0 / e1)
        out[i] = scale * (f ** e1 - 1.0)
    return out


@numba.njit(cache=True)
def _jacobian(x, pts, base, upper):  # pragma: no cover - compiled
    """Forward differences of :func:`_residuals` (backward where a step would leave the bounds)."""
    r0 = _residuals(x, pts, base)
    jac = np.empty((len(pts), len(x)))
    for j in range(len(x)):
        h = 1.4901161193847656e-08 * max(1.0, abs(x[j]))     # the square root of double precision
        if x[j] + h > upper[j]:
            h = -h
        xh = x.copy()
        xh[j] += h
        jac[:, j] = (_residuals(xh, pts, base) - r0) / h
    return jac


def fit(points: np.ndarray, cfg: SuperquadricConfig = SuperquadricConfig(), viewpoint=(0.0, 0.0, 0.0),
        rng: np.random.Generator | None = None) -> Superquadric | None:
    """The least-squares superquadric of ``points`` (N x 3, metres) seen from ``viewpoint``; ``None`` for too few.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> t, z = rng.uniform(np.pi / 2, 3 * np.pi / 2, 600), rng.uniform(-0.1, 0.1, 600)
    >>> side = np.stack([0.04 * np.cos(t), 0.04 * np.sin(t), z], 1) + [0.0, 0.0, 1.0]   # the near half of a can
    >>> classify(fit(side[:, [0, 2, 1]], viewpoint=(-1.0, 1.0, 0.0))).label
    'cylinder'
    """
    from scipy.optimize import least_squares

    pts = np.asarray(points, float)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) < cfg.min_points:
        return None
    rng = rng or np.random.default_rng(cfg.seed)
    if len(pts) > cfg.max_points:
        pts = pts[rng.choice(len(pts), cfg.max_points, replace=False)]
    mean = pts.mean(0)
    _, vecs = np.linalg.eigh(np.cov((pts - mean).T))
    view = mean - np.asarray(viewpoint, float)
    view /= max(np.linalg.norm(view), 1e-12)
    lo_e, hi_e = cfg.exponent_bounds
    best = None
    for k in range(3):                          # each principal axis in turn as the frame's z-axis
        axes = np.roll(vecs, -k - 1, axis=1)     # columns: x, y, z
        if np.linalg.det(axes) < 0:
            axes[:, 0] = -axes[:, 0]
        local = (pts - mean) @ axes
        half = np.maximum(0.5 * (local.max(0) - local.min(0)), 0.005)
        depth = 0.5 * float(np.min(half))     # the unseen half of the object lies behind what is seen
        centre = mean + depth * view
        half = half + np.abs(axes.T @ view) * depth
        x0 = np.concatenate([half, [1.0, 1.0], centre, np.zeros(3)])
        lower = np.concatenate([np.full(3, 0.003), [lo_e, lo_e], centre - 0.3, np.full(3, -np.pi)])
        upper = np.concatenate([np.full(3, 0.5), [hi_e, hi_e], centre + 0.3, np.full(3, np.pi)])
        x0 = np.clip(x0, lower + 1e-9, upper - 1e-9)
        sol = least_squares(_residuals, x0, jac=lambda x, p, b: _jacobian(x, p, b, upper), bounds=(lower, upper),
                            args=(np.ascontiguousarray(pts), np.ascontiguousarray(axes)),
                            max_nfev=cfg.max_evaluations, x_scale="jac")
        cost = float(np.mean(sol.fun ** 2))
        if best is None or cost < best[0]:
            best = (cost, sol.x, axes)
    cost, x, axes = best
    return Superquadric(size=x[:3].copy(), exponents=x[3:5].copy(), centre=x[5:8].copy(),
                        rotation=axes @ _rodrigues(x[8:11]), cost=cost)


def classify(sq: Superquadric | None, round_exponent: float = SuperquadricConfig.round_exponent):
    """The object primitive a fitted superquadric names (``None`` without a fit): how many exponents are round."""
    return None if sq is None else _primitive(sq.exponents, round_exponent)


def _primitive(exponents, round_exponent: float) -> ObjectPrimitive:
    """None of the exponents round: a hexahedron; one: a cylinder; both: a sphere."""
    return ObjectPrimitive(int(sum(float(e) > round_exponent for e in exponents)))


def exponents_of_objects(scan, seg, cfg: SuperquadricConfig = SuperquadricConfig()) -> dict:
    """``{estimated object: (e1, e2) or None}`` of every object of a segmentation (camera at the origin)."""
    return exponents_of_segmentations([scan], [seg], cfg, workers=1)[0]


def exponents_of_segmentations(scans, segs, cfg: SuperquadricConfig = SuperquadricConfig(),
                               workers: int | None = None) -> list:
    """:func:`exponents_of_objects` of every ``(scan, segmentation)`` pair, one dict per pair.

    The objects' fits (a tenth of a second or more each) are shared among worker processes
    (:func:`repro.workers.imap`) from :data:`POOL_FROM_OBJECTS` objects on, or always
    ``workers`` of them when given; the answers are the same as in one process (each fit
    has its own seeded generator).
    """
    from ..workers import imap

    scans, segs = list(scans), list(segs)
    jobs, owner = [], []
    for i, (scan, seg) in enumerate(zip(scans, segs)):
        pts = np.asarray(scan.points, float).reshape(-1, 3)
        lab = np.asarray(seg.object_label).ravel()
        for o in range(seg.n_objects):
            jobs.append((pts[lab == o], cfg, cfg.seed + o))
            owner.append((i, o))
    out = [{} for _ in segs]
    for (i, o), e in zip(owner, imap(_exponents_of_points, jobs, workers, pool_from=POOL_FROM_OBJECTS)):
        out[i][o] = e
    return out


POOL_FROM_OBJECTS = 64
"""Fewest objects whose fits :func:`exponents_of_segmentations` hands to worker processes.

Measured here on 52 simulated objects (~0.07 s a fit): one process 3.7 s, two workers
4.5 s (a ~2 s start, and each fit ~30 % slower beside the other), so two workers pay off
from about 60 objects on (chapter 6: 300; chapter 9: 100-200 a call)."""


def _exponents_of_points(job):
    pts, cfg, seed = job
    sq = fit(pts, cfg, rng=np.random.default_rng(seed))
    return None if sq is None else tuple(float(e) for e in sq.exponents)


def name_of(exponents, round_exponent: float) -> str:
    """The object primitive's name that exponents ``(e1, e2)`` give, ``""`` for no fit."""
    return "" if exponents is None else _primitive(exponents, round_exponent).label


def choose_threshold(exponents, truths, grid=np.round(np.arange(0.15, 1.41, 0.05), 2)) -> float:
    """The round-exponent threshold of ``grid`` that names most training objects right (the middle of the first run of best ones).

    ``exponents``: per object ``(e1, e2)`` or ``None``; ``truths``: their primitive names.
    """
    truths = list(truths)
    scores = np.array([sum(name_of(e, t) == y for e, y in zip(exponents, truths)) for t in grid])
    best = np.flatnonzero(scores == scores.max())
    run = best[:np.argmax(np.diff(np.append(best, best[-1] + 2)) > 1) + 1]   # the first run of best thresholds
    return float(grid[run[len(run) // 2]])


def object_exponents(scans, seg_cfg=None, cfg: SuperquadricConfig = SuperquadricConfig()):
    """``(exponents, truths)`` of every true object of ``scans`` (``meta["objects"]``, in order): the exponents
    of the estimated object that holds most of its points (``None`` where there is none or no fit), and its
    primitive's name. On training scenes, what :func:`choose_threshold` learns from; on test scenes, with
    :func:`name_of`, the peer's answers in the rows' order of
    :func:`repro.approximation_experiment.object_predictions`."""
    import warnings

    from ..eval.matching import estimate_of_each_object
    from ..segmentation import SegmentationConfig, SegmentationWarning, segment

    scans = list(scans)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        segs = [segment(scan, seg_cfg or SegmentationConfig()) for scan in scans]
    exps, truths = [], []
    for scan, seg, found in zip(scans, segs, exponents_of_segmentations(scans, segs, cfg)):
        matched = estimate_of_each_object(scan.labels["object_id"], seg.object_label, len(scan.meta["objects"]))
        exps += [found.get(int(m)) if m >= 0 else None for m in matched]
        truths += [d["primitive"] for d in scan.meta["objects"]]
    return exps, truths


def scan_exponents(scan, seg_cfg=None, cfg: SuperquadricConfig = SuperquadricConfig()):
    """:func:`object_exponents` of one scan."""
    return object_exponents([scan], seg_cfg, cfg)


def threshold_from_scenes(seeds, seg_cfg=None, cfg: SuperquadricConfig = SuperquadricConfig(), scene=None,
                          progress: bool = True) -> float:
    """:func:`choose_threshold` on the objects of the simulated training scenes ``seeds`` (their exponents cached:
    stage ``"superquadric-exponents"`` of :mod:`repro.cache`)."""
    import functools

    from .. import cache
    from ..data.scans import map_scans, scans_key
    from ..scene import SceneConfig
    from ..segmentation import SegmentationConfig

    scene = scene or SceneConfig()
    seg_cfg = seg_cfg or SegmentationConfig()
    seeds = [int(s) for s in seeds]
    fit_cfg = {k: v for k, v in dataclasses.asdict(cfg).items() if k != "round_exponent"}
    k = cache.key("superquadric-exponents", {"seeds": seeds, "segmentation": dataclasses.asdict(seg_cfg),
                                             "fit": fit_cfg}, [scans_key(scene)])

    def make():
        exps, truths = [], []
        for e, t in map_scans(functools.partial(scan_exponents, seg_cfg=seg_cfg, cfg=cfg), seeds, scene,
                              progress=progress, desc="superquadric exponents", pool_from=4):  # ~2 s a scan
            exps += e
            truths += t
        return {"exponents": np.array([e if e is not None else (np.nan, np.nan) for e in exps], float).reshape(-1, 2),
                "truths": np.array(truths, dtype=str)}

    z = cache.load_or_make(k, make, cache.save_arrays, cache.load_arrays)
    exps = [None if np.isnan(e).any() else tuple(e) for e in z["exponents"]]
    return choose_threshold(exps, [str(t) for t in z["truths"]])
