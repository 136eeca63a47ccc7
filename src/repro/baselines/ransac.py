"""The RANSAC baseline of the paper's Figure 7: surface primitive by model fitting.

For each surface segment a plane, a cylinder and a sphere are fitted by RANSAC (minimal
samples: three points for a plane, two points with normals for a cylinder, four points
for a sphere); a point supports a model when it lies within ``distance`` of it and its
normal is within ``angle`` of the model's. The best-supported model names the surface:
cylinder -> cylindrical surface, sphere -> spherical cap; for a plane the outline of its
points decides between rectangle and disk (do the convex hull's corners lie on a circle?). The simpler model wins when it
explains nearly as many points (``prefer_simpler``), as in Schnabel et al.'s scoring.
The paper gives no details of its RANSAC; these are our choices.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..primitives import SurfacePrimitive


@dataclasses.dataclass(frozen=True)
class RansacConfig:
    """Thresholds of the baseline (metres, degrees)."""

    iterations: int = 200
    distance: float = 0.004
    angle: float = 30.0
    max_radius: float = 0.5
    sample_points: int = 600
    prefer_simpler: float = 0.97
    seed: int = 0


def _support(dist, cosang, cfg):
    return (np.abs(dist) < cfg.distance) & (cosang > math.cos(math.radians(cfg.angle)))


def _planes(p, n, rng, cfg):
    idx = rng.integers(0, len(p), (cfg.iterations, 3))
    a, b, c = p[idx[:, 0]], p[idx[:, 1]], p[idx[:, 2]]
    nn = np.cross(b - a, c - a)
    norm = np.linalg.norm(nn, axis=1)
    ok = norm > 1e-9
    nn = nn[ok] / norm[ok, None]
    d = -(nn * a[ok]).sum(1)
    dist = p @ nn.T + d
    score = _support(dist, np.abs(n @ nn.T), cfg).sum(0)
    return (int(score.max()), nn[score.argmax()], d[score.argmax()]) if len(score) else (0, None, None)


def _spheres(p, n, rng, cfg):
    idx = rng.integers(0, len(p), (cfg.iterations, 4))
    best = (0, None)
    for k in idx:
        q = p[k]
        A = np.c_[2 * q, np.ones(4)]
        try:
            x = np.linalg.solve(A, (q ** 2).sum(1))
        except np.linalg.LinAlgError:
            continue
        c = x[:3]
        r2 = x[3] + c @ c
        if not 0 < r2 < cfg.max_radius ** 2:
            continue
        v = p - c
        dist = np.linalg.norm(v, axis=1)
        s = int(_support(dist - math.sqrt(r2), np.abs((v / np.maximum(dist, 1e-12)[:, None] * n).sum(1)), cfg).sum())
        if s > best[0]:
            best = (s, (c, math.sqrt(r2)))
    return best


def _cylinders(p, n, rng, cfg):
    idx = rng.integers(0, len(p), (cfg.iterations, 2))
    best = (0, None)
    for i, j in idx:
        a = np.cross(n[i], n[j])
        na = np.linalg.norm(a)
        if na < 0.05:                       # normals (nearly) parallel: no axis
            continue
        a /= na
        # 2-D lines p + t n in the plane perpendicular to the axis; their crossing is the axis
        e1 = n[i] - (n[i] @ a) * a
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(a, e1)
        P = np.array([[p[i] @ e1, p[i] @ e2], [p[j] @ e1, p[j] @ e2]])
        D = np.array([[n[i] @ e1, n[i] @ e2], [n[j] @ e1, n[j] @ e2]])
        M = np.array([D[0], -D[1]]).T
        try:
            t = np.linalg.solve(M, P[1] - P[0])
        except np.linalg.LinAlgError:
            continue
        c2 = P[0] + t[0] * D[0]
        r = float(np.linalg.norm(P[0] - c2))
        if not 0 < r < cfg.max_radius:
            continue
        c = c2[0] * e1 + c2[1] * e2
        v = p - c
        v = v - np.outer(v @ a, a)
        dist = np.linalg.norm(v, axis=1)
        s = int(_support(dist - r, np.abs((v / np.maximum(dist, 1e-12)[:, None] * n).sum(1)), cfg).sum())
        if s > best[0]:
            best = (s, (c, a, r))
    return best


def outline_is_rectangle(points_2d: np.ndarray, roundness: float = 0.06) -> bool:
    """True unless the convex hull's corners lie on a circle (a disk's outline).

    A circle is fitted to the hull's vertices (algebraically); a disk's vertices stay
    within a few per cent of its radius, a rectangle's corners stand out by far more.
    """
    try:
        hull = ConvexHull(points_2d)
    except QhullError:
        return True
    v = points_2d[hull.vertices]
    A = np.c_[2 * v, np.ones(len(v))]
    x = np.linalg.lstsq(A, (v ** 2).sum(1), rcond=None)[0]
    r = math.sqrt(max(x[2] + x[0] ** 2 + x[1] ** 2, 1e-12))
    spread = float(np.sqrt(np.mean((np.hypot(v[:, 0] - x[0], v[:, 1] - x[1]) - r) ** 2))) / r
    return spread > roundness


def classify_segment(points: np.ndarray, normals: np.ndarray, cfg: RansacConfig = RansacConfig(),
                     rng: np.random.Generator | None = None) -> SurfacePrimitive:
    """Surface primitive of one segment by RANSAC model selection."""
    p, n = np.asarray(points, float), np.asarray(normals, float)
    ok = np.all(np.isfinite(p), 1) & np.all(np.isfinite(n), 1)
    p, n = p[ok], n[ok]
    if len(p) < 4:
        return SurfacePrimitive.RECTANGLE
    rng = rng or np.random.default_rng(cfg.seed)
    if len(p) > cfg.sample_points:
        take = rng.choice(len(p), cfg.sample_points, replace=False)
        p, n = p[take], n[take]
    s_plane, nn, d = _planes(p, n, rng, cfg)
    if nn is None:                         # every sample degenerate (points on a line): least squares
        c = p.mean(0)
        nn = np.linalg.svd(p - c, full_matrices=False)[2][-1]
        d = -float(nn @ c)
    s_cyl, _ = _cylinders(p, n, rng, cfg)
    s_sph, _ = _spheres(p, n, rng, cfg)
    best = max(s_plane, s_cyl, s_sph)
    if s_plane >= cfg.prefer_simpler * best:
        dist = p @ nn + d
        inl = p[np.abs(dist) < cfg.distance]
        e1 = np.cross(nn, [1.0, 0, 0] if abs(nn[0]) < 0.9 else [0, 1.0, 0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(nn, e1)
        xy = np.c_[inl @ e1, inl @ e2] if len(inl) >= 3 else np.c_[p @ e1, p @ e2]
        return SurfacePrimitive.RECTANGLE if outline_is_rectangle(xy) else SurfacePrimitive.DISK
    if s_cyl >= cfg.prefer_simpler * best:
        return SurfacePrimitive.CYLINDRICAL_SURFACE
    return SurfacePrimitive.SPHERICAL_CAP
