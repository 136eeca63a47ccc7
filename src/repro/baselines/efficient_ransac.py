"""Efficient RANSAC (Schnabel, Wahl and Klein 2007) from CGAL: the non-learned peer of Figures 7 and 8.

CGAL's implementation (``CGAL.CGAL_Shape_detection.efficient_RANSAC``, PyPI package
``cgal``) detects planes, cylinders and spheres in a point set with normals, each shape
with the points it explains. We use it as it comes, at thresholds matching our own
RANSAC baseline (4 mm, 30 degrees) and not tuned on any test scene:

* **surface primitive** (Figure 7): the detected shape explaining most of a segment's
  points names it (cylinder -> cylindrical surface, sphere -> spherical cap; a plane is
  a rectangle or a disk by the outline test of :mod:`repro.baselines.ransac`); a
  segment where nothing is detected gets no answer (a failure).
* **object primitive** (Figure 8): Efficient RANSAC runs on the object's points; every
  detected shape votes with its points for an object primitive through Figure 1
  (rectangle -> hexahedron, disk or cylinder -> cylinder, sphere -> sphere).

CGAL's generator is its own (not seeded from Python); chapter 6 reports the run it got.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..primitives import OBJECT_OF_SURFACE, ObjectPrimitive, SurfacePrimitive
from .ransac import outline_is_rectangle


@dataclasses.dataclass(frozen=True)
class EfficientRansacConfig:
    """Parameters passed to CGAL (metres; ``normal_threshold`` is the cosine of 30 degrees)."""

    epsilon: float = 0.004
    cluster_epsilon: float = 0.015
    normal_threshold: float = math.cos(math.radians(30.0))
    probability: float = 0.05
    min_points: int = 20
    min_share: float = 0.05
    max_points: int = 3000


def _cgal():
    from CGAL import CGAL_Point_set_3
    from CGAL.CGAL_Kernel import Point_3, Vector_3
    from CGAL.CGAL_Shape_detection import efficient_RANSAC

    return CGAL_Point_set_3.Point_set_3, Point_3, Vector_3, efficient_RANSAC


def detect(points: np.ndarray, normals: np.ndarray, cfg: EfficientRansacConfig = EfficientRansacConfig()):
    """Run CGAL's Efficient RANSAC; returns ``[(kind, point indices), ...]`` (kind: plane, cylinder, sphere)."""
    Point_set_3, Point_3, Vector_3, efficient_RANSAC = _cgal()
    p, n = np.asarray(points, float), np.asarray(normals, float)
    ok = np.flatnonzero(np.all(np.isfinite(p), 1) & np.all(np.isfinite(n), 1))
    if len(ok) > cfg.max_points:
        ok = ok[np.linspace(0, len(ok) - 1, cfg.max_points).astype(int)]
    if len(ok) < cfg.min_points:
        return []
    ps = Point_set_3()
    ps.add_normal_map()
    for i in ok:
        ps.insert(Point_3(*p[i]), Vector_3(*n[i]))
    shape_map = ps.add_int_map("shape")
    info = list(efficient_RANSAC(ps, shape_map, min_points=max(cfg.min_points, int(cfg.min_share * len(ok))),
                                 epsilon=cfg.epsilon, cluster_epsilon=cfg.cluster_epsilon,
                                 normal_threshold=cfg.normal_threshold, probability=cfg.probability,
                                 planes=True, cylinders=True, spheres=True))
    assigned = np.array([shape_map.get(i) for i in ps.indices()], int)
    out = []
    for k, text in enumerate(info):
        kind = text.split("Type:")[-1].split()[0] if "Type:" in text else "unknown"
        out.append((kind, ok[assigned == k]))
    return out


def _plane_kind(p: np.ndarray) -> SurfacePrimitive:
    c = p.mean(0)
    _, _, vt = np.linalg.svd(p - c, full_matrices=False)
    xy = (p - c) @ vt[:2].T
    return SurfacePrimitive.RECTANGLE if outline_is_rectangle(xy) else SurfacePrimitive.DISK


def _surface_of(kind: str, pts: np.ndarray):
    if kind == "plane":
        return _plane_kind(pts) if len(pts) >= 3 else SurfacePrimitive.RECTANGLE
    if kind == "cylinder":
        return SurfacePrimitive.CYLINDRICAL_SURFACE
    if kind == "sphere":
        return SurfacePrimitive.SPHERICAL_CAP
    return None


def classify_segment(points: np.ndarray, normals: np.ndarray, cfg: EfficientRansacConfig = EfficientRansacConfig()):
    """Surface primitive of one segment (``None`` when CGAL detects nothing)."""
    shapes = [(k, idx) for k, idx in detect(points, normals, cfg) if len(idx)]
    if not shapes:
        return None
    kind, idx = max(shapes, key=lambda s: len(s[1]))
    return _surface_of(kind, np.asarray(points, float)[idx])


def classify_object(points: np.ndarray, normals: np.ndarray, cfg: EfficientRansacConfig = EfficientRansacConfig()):
    """Object primitive of one object's points (``None`` when CGAL detects nothing)."""
    votes = np.zeros(len(ObjectPrimitive))
    pts = np.asarray(points, float)
    for kind, idx in detect(points, normals, cfg):
        s = _surface_of(kind, pts[idx]) if len(idx) else None
        if s is not None:
            votes[OBJECT_OF_SURFACE[s]] += len(idx)
    return ObjectPrimitive(int(np.argmax(votes))) if votes.any() else None
