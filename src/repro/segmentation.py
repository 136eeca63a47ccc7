"""Support removal, object split and the paper's two-step surface segmentation (Sec. 3.2).

Pipeline for one scan (:func:`segment`):

1. **Support plane.** A seeded RANSAC plane fit (:func:`ransac_plane`, explicit numpy
   generator: Open3D's threaded one gave slightly different planes from run to run) on
   a subsample of the valid points, refitted by least squares to its inliers
   (:func:`refine_plane`); the plane's points
   (and everything behind it) are the support. The normal is turned
   towards the camera, so "above the support" has a sign, whatever the support's height
   or tilt.
2. **Normals.** On an organized cloud, from the pixel grid: points averaged over a
   small window of object pixels, then the cross product of the horizontal and vertical
   differences of those averages (the idea of PCL's integral-image normals, compiled
   with numba).
   Unorganized clouds fall back to Open3D's k-d-tree estimator. Pixels the grid leaves
   without a normal (no valid neighbour on a row or a column: faces seen nearly edge-on,
   where the sensor drops most returns) take theirs from their ``lone_knn`` nearest
   object-candidate points in 3-D and are linked to them (:func:`lone_neighbours`), so
   such a face is not lost as scattered single pixels.
3. **Objects.** Connected components of the neighbour graph (pixel neighbours, or k
   nearest neighbours) whose edges are shorter than ``cluster_distance``: Euclidean
   clustering. Clusters under ``min_object_points`` are dropped, with a warning (specks
   under :data:`MIN_REPORTED_CLUSTER` points, stray returns, without one). With
   ``object_split="convexity"`` (ours, beyond the paper) the clusters are cut further,
   after step 1, where their step-1 segments meet along concave connections
   (:mod:`repro.object_split`), so objects that touch come apart; with
   ``object_split="convexity+stacks"`` stacked objects are also cut at the height of the
   face one stands on, where step 1 grew one piece over both.
4. **Step 1** (Eq. 1, after Aldoma et al.): region growing in which a neighbour ``j`` of
   the current point ``h`` joins the segment when ``|p_h - p_j| < t_d`` and the angle
   between ``n_j`` and the segment's running mean normal is below ``t_n``. The paper
   prints the second condition as ``n_h . n_j < t_n``; read literally it would join
   points whose normals *disagree*, so we implement the intent (an angle below a
   threshold, i.e. ``n_h . n_j > cos t_n``). Seeds are taken smoothest first.
5. **Step 2**: two adjacent step-1 segments merge when the share of their boundary
   neighbour pairs whose normals agree within ``boundary_angle`` reaches
   ``merge_ratio`` (the paper's ratio of similar-normal boundary points to boundary
   points). Merges are transitive (a cylinder side cut into strips becomes one).
   Segments still under ``min_segment_points`` join the neighbour they share the longest
   boundary with.

The graph steps (pixel-neighbour edges, clusters, adjacency, the growing loop) are
compiled with numba; the rest is vectorized numpy/scipy.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import warnings

import numba
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .cache import ReuseScope
from .io import Scan, open3d, units_problem


OBJECT_SPLITS = ("euclidean", "convexity", "convexity+stacks")
"""Object splits: Euclidean clustering alone (the paper's); its clusters cut further along
concave connections of their step-1 pieces; and that, with stacked objects also cut at
their contact height (both :mod:`repro.object_split`)."""

MIN_REPORTED_CLUSTER = 10
"""Dropped clusters of fewer points (stray returns, mostly pairs of lone pixels) get no warning."""


class SegmentationError(ValueError):
    """The scan cannot be segmented (nothing valid, no support plane)."""


class SegmentationWarning(UserWarning):
    """Something was dropped or could not be done; the result is still usable."""


@dataclasses.dataclass(frozen=True)
class SegmentationConfig:
    """Thresholds of the segmentation. Distances in metres, angles in degrees.

    The paper gives no values; these were chosen on training scenes (chapter 2 shows
    how the scores move with them).
    """

    plane_distance: float = 0.008
    plane_iterations: int = 200
    plane_sample_stride: int = 10
    min_support_fraction: float = 0.05
    max_object_height: float = 0.6
    normal_radius_px: int = 1
    knn: int = 12
    cluster_distance: float = 0.02
    min_object_points: int = 100
    t_d: float = 0.02
    t_n: float = 35.0
    boundary_angle: float = 20.0
    merge_ratio: float = 0.6
    min_boundary_pairs: int = 4
    min_segment_points: int = 60
    lone_knn: int = 8
    step2: bool = True
    seed: int = 0
    object_split: str = "euclidean"
    convex_radius: float = 0.03
    convex_smooth_angle: float = 45.0

    def __post_init__(self) -> None:
        for name in ("plane_distance", "cluster_distance", "t_d", "max_object_height"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("t_n", "boundary_angle"):
            if not 0 < getattr(self, name) < 180:
                raise ValueError(f"{name} is an angle in (0, 180) degrees, got {getattr(self, name)}")
        if not 0 <= self.merge_ratio <= 1:
            raise ValueError(f"merge_ratio must lie in [0, 1], got {self.merge_ratio}")
        if self.normal_radius_px < 1 or self.knn < 3 or self.plane_iterations < 1 or self.plane_sample_stride < 1:
            raise ValueError("normal_radius_px >= 1, knn >= 3, plane_iterations >= 1 and plane_sample_stride >= 1")
        if self.object_split not in OBJECT_SPLITS:
            raise ValueError(f"object_split must be one of {OBJECT_SPLITS}, got {self.object_split!r}")
        if self.lone_knn != 0 and self.lone_knn < 3:
            raise ValueError(f"lone_knn is 0 (off) or at least 3 neighbours (a plane needs 3), got {self.lone_knn}")


@dataclasses.dataclass(eq=False)
class Segmentation:
    """Result of :func:`segment`, shaped like the scan (H x W, or N for unorganized clouds).

    Attributes
    ----------
    object_label, segment_label : numpy.ndarray
        int32; -1 = support, invalid or unassigned. Segment labels are unique over the scan.
    step1_label : numpy.ndarray
        Segment labels after step 1 only.
    normals : numpy.ndarray
        Unit normals (towards the camera), NaN where none.
    plane : numpy.ndarray or None
        Support plane ``(n, c)``, ``n . p + c = 0``, normal towards the camera.
    support : numpy.ndarray
        bool, the support plane's points.
    warnings : list of str
    """

    object_label: np.ndarray
    segment_label: np.ndarray
    step1_label: np.ndarray
    normals: np.ndarray
    plane: np.ndarray | None
    support: np.ndarray
    warnings: list

    @property
    def n_objects(self) -> int:
        """Number of objects found."""
        return int(self.object_label.max()) + 1 if self.object_label.size else 0


# ----------------------------------------------------------------------------- plane

def fit_support_plane(points: np.ndarray, cfg: SegmentationConfig = SegmentationConfig(),
                      rows: np.ndarray | None = None) -> np.ndarray:
    """Seeded RANSAC plane of the largest plane among ``points`` (N x 3, finite), refitted.

    The RANSAC (:func:`ransac_plane`) runs on every ``plane_sample_stride``-th point with
    ``plane_iterations`` hypotheses drawn from ``numpy.random.default_rng(cfg.seed)``; the
    best plane is then refitted to its inliers (:func:`refine_plane`). We do not use
    Open3D's ``segment_plane`` here: it runs its hypotheses on several threads and, in
    Open3D 0.20, returned slightly different planes for the same scan and seed (see the
    function's notes), which made the training sets, and so the networks, differ
    between runs.

    ``rows`` (indices into ``points``), when given, are the points to use: a caller with
    the valid points of a scan as indices need not copy them all for a sample.

    Returns ``(a, b, c, d)`` with ``a x + b y + c z + d = 0``, unit normal, turned towards
    the camera at the origin (``d > 0``).

    Raises
    ------
    SegmentationError
        Too few points, or no plane holding ``min_support_fraction`` of them.

    Notes
    -----
    Measured before this change: calling ``segment`` six times in one process on
    training scene 27 gave two support planes (differences ~1e-6) with Open3D's RANSAC,
    although ``open3d.utility.random.seed`` was set before every call (upstream:
    isl-org/Open3D#7270).
    """
    pts = np.asarray(points, np.float64)
    n = len(pts) if rows is None else len(rows)
    if n < 3:
        raise SegmentationError(f"cannot fit a support plane to {n} points")
    step = cfg.plane_sample_stride if n > 3 * cfg.plane_sample_stride else 1
    sample = pts[::step] if rows is None else pts[rows[::step]]
    model, n_inliers = ransac_plane(sample, cfg.plane_distance, cfg.plane_iterations,
                                    np.random.default_rng(cfg.seed))
    if n_inliers < max(3, cfg.min_support_fraction * len(sample)):
        raise SegmentationError(
            f"no support plane: the best plane holds {n_inliers} of {len(sample)} sampled points "
            f"(< {cfg.min_support_fraction:.0%}); is there a desk or floor in view?")
    model = refine_plane(sample, model, cfg.plane_distance)
    return -model if model[3] < 0 else model


@numba.njit(cache=True)
def _count_inliers(xyz, planes, distance):  # pragma: no cover - compiled
    """Number of points within ``distance`` of each plane (rows ``a, b, c, d``); ``xyz`` is
    3 x N (coordinates in rows, so the loop over points reads memory in order and vectorizes)."""
    counts = np.zeros(planes.shape[0], np.int64)
    x, y, z = xyz[0], xyz[1], xyz[2]
    for h in range(planes.shape[0]):
        a, b, c, d = planes[h, 0], planes[h, 1], planes[h, 2], planes[h, 3]
        n = 0
        for i in range(x.shape[0]):
            if abs(a * x[i] + b * y[i] + c * z[i] + d) < distance:
                n += 1
        counts[h] = n
    return counts


def ransac_plane(points: np.ndarray, distance: float, iterations: int,
                 rng: np.random.Generator) -> tuple[np.ndarray, int]:
    """Plane through three random points that has the most points within ``distance``.

    Every hypothesis is drawn from ``rng`` up front and scored in one compiled loop, so
    the result depends on the points and the generator only (ties go to the first
    hypothesis). Degenerate triples (repeated or collinear points) score nothing.

    Returns
    -------
    model : numpy.ndarray
        ``(a, b, c, d)``, unit normal (zeros when every triple was degenerate).
    n_inliers : int

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> pts = np.c_[rng.uniform(-1, 1, (200, 2)), np.zeros(200)]
    >>> model, n = ransac_plane(pts, 0.01, 20, np.random.default_rng(1))
    >>> n, bool(abs(model[2]) > 0.999)
    (200, True)
    """
    pts = np.ascontiguousarray(points, np.float64)
    if len(pts) < 3:
        return np.zeros(4), 0
    tri = pts[rng.integers(0, len(pts), size=(iterations, 3))]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(normal, axis=1)
    good = norm > 1e-12
    normal[good] /= norm[good, None]
    normal[~good] = 0.0
    planes = np.c_[normal, -np.einsum("ij,ij->i", normal, tri[:, 0])]
    counts = _count_inliers(np.ascontiguousarray(pts.T), np.ascontiguousarray(planes), float(distance))
    counts[~good] = 0
    best = int(np.argmax(counts))
    return planes[best], int(counts[best])


def refine_plane(points: np.ndarray, model: np.ndarray, distance: float, rounds: int = 3) -> np.ndarray:
    """Least-squares refit of a plane ``(a, b, c, d)`` to the points within ``distance`` of it.

    A few rounds of refitting to the inliers (the smallest principal axis of their
    scatter) use all inliers of the sample rather than the three points of the RANSAC
    hypothesis; they stop when the plane no longer changes.
    """
    pts = np.asarray(points, np.float64)
    for _ in range(rounds):
        inl = pts[np.abs(pts @ model[:3] + model[3]) < distance]
        if len(inl) < 3:
            break
        c = inl.mean(axis=0)
        d = inl - c
        _, v = np.linalg.eigh(d.T @ d)
        n = v[:, 0]
        n = n if n @ model[:3] >= 0 else -n
        new = np.array([n[0], n[1], n[2], -n @ c])
        if np.array_equal(new, model):
            break
        model = new
    return model


# ----------------------------------------------------------------------------- normals

@numba.njit(cache=True)
def _finite(x):  # pragma: no cover - compiled
    """``x`` as numpy.nan_to_num gives it: NaN 0, infinities the largest finite doubles."""
    if math.isfinite(x):
        return x
    if math.isnan(x):
        return 0.0
    return 1.7976931348623157e308 if x > 0 else -1.7976931348623157e308


@numba.njit(cache=True)
def _window_means(points, mask, k):  # pragma: no cover - compiled
    """Mean of the mask points in the (2k+1)^2 window around every mask pixel."""
    h, w = mask.shape
    means = np.zeros((h, w, 3))
    for v in range(h):
        for u in range(w):
            if not mask[v, u]:
                continue
            n = 0
            sx = sy = sz = 0.0
            for y in range(max(v - k, 0), min(v + k + 1, h)):
                for x in range(max(u - k, 0), min(u + k + 1, w)):
                    if mask[y, x]:
                        sx += _finite(points[y, x, 0])
                        sy += _finite(points[y, x, 1])
                        sz += _finite(points[y, x, 2])
                        n += 1
            means[v, u, 0] = sx / n
            means[v, u, 1] = sy / n
            means[v, u, 2] = sz / n
    return means


@numba.njit(cache=True)
def _grid_normals(points, mask, k):  # pragma: no cover - compiled
    h, w = mask.shape
    normals = np.full((h, w, 3), np.nan, np.float32)
    means = _window_means(points, mask, k)
    du = np.empty(3)
    dv = np.empty(3)
    for v in range(h):
        for u in range(w):
            if not mask[v, u]:
                continue
            ok = True
            for axis in range(2):
                d = du if axis == 0 else dv
                v1, u1 = (v, u + k) if axis == 0 else (v + k, u)
                v0, u0 = (v, u - k) if axis == 0 else (v - k, u)
                has1 = 0 <= v1 < h and 0 <= u1 < w and mask[v1, u1]
                has0 = 0 <= v0 < h and 0 <= u0 < w and mask[v0, u0]
                if not (has0 or has1):
                    ok = False
                    break
                for i in range(3):
                    a = means[v1, u1, i] if has1 else means[v, u, i]
                    b = means[v0, u0, i] if has0 else means[v, u, i]
                    d[i] = a - b
            if not ok:
                continue
            nx = du[1] * dv[2] - du[2] * dv[1]
            ny = du[2] * dv[0] - du[0] * dv[2]
            nz = du[0] * dv[1] - du[1] * dv[0]
            norm = math.sqrt(nx * nx + ny * ny + nz * nz)
            if norm == 0:
                continue
            if nx * means[v, u, 0] + ny * means[v, u, 1] + nz * means[v, u, 2] > 0:   # turn towards the camera
                norm = -norm
            normals[v, u, 0] = nx / norm
            normals[v, u, 1] = ny / norm
            normals[v, u, 2] = nz / norm
    return normals


def grid_normals(points: np.ndarray, mask: np.ndarray, radius: int = 1) -> np.ndarray:
    """Normals of an organized cloud from its pixel grid (NaN outside ``mask``).

    Points are averaged over a ``(2 radius + 1)^2`` window of ``mask`` pixels; the normal
    is the cross product of the differences of those averages ``radius`` pixels to either
    side along the row and the column (one-sided where a side is outside the mask),
    turned towards the camera. Only ``mask`` pixels enter any average, so objects do not
    blur into the desk behind them.
    """
    p = np.ascontiguousarray(points, np.float64)
    m = np.ascontiguousarray(mask, np.bool_)
    if p.shape[:2] != m.shape:
        raise ValueError(f"points {p.shape} and mask {m.shape} differ in size")
    return _grid_normals(p, m, int(radius))        # non-finite mask points are read as nan_to_num's


def knn_normals(points: np.ndarray, k: int = 12) -> np.ndarray:
    """Normals of an unorganized cloud (Open3D k-d-tree estimator), turned towards the camera."""
    o3d = open3d()

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, np.float64)))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(k))
    n = np.asarray(pcd.normals)
    flip = np.einsum("ij,ij->i", n, points) > 0
    n[flip] *= -1
    return n


# ----------------------------------------------------------------------------- graph

@numba.njit(cache=True)
def _grid_edges(points, mask):  # pragma: no cover - compiled
    h, w = mask.shape
    n = 0
    for dv, du in ((0, 1), (1, 0), (1, 1), (1, -1)):
        for v in range(h - dv):
            for u in range(max(0, -du), w - max(0, du)):
                if mask[v, u] and mask[v + dv, u + du]:
                    n += 1
    edges = np.empty((n, 2), np.int64)
    length = np.empty(n)
    i = 0
    for dv, du in ((0, 1), (1, 0), (1, 1), (1, -1)):
        for v in range(h - dv):
            for u in range(max(0, -du), w - max(0, du)):
                if mask[v, u] and mask[v + dv, u + du]:
                    edges[i, 0] = v * w + u
                    edges[i, 1] = (v + dv) * w + u + du
                    x = points[v, u, 0] - points[v + dv, u + du, 0]
                    y = points[v, u, 1] - points[v + dv, u + du, 1]
                    z = points[v, u, 2] - points[v + dv, u + du, 2]
                    length[i] = math.sqrt(x * x + y * y + z * z)
                    i += 1
    return edges, length


def grid_edges(mask: np.ndarray, points: np.ndarray | None = None):
    """Pixel-neighbour pairs (8-neighbourhood) between ``mask`` pixels, as flat indices (E x 2).

    With ``points`` (H x W x 3), also returns the length of every pair.
    """
    m = np.ascontiguousarray(mask, np.bool_)
    if m.ndim != 2:
        raise ValueError(f"grid_edges needs an H x W mask, got shape {m.shape}")
    p = np.zeros(m.shape + (3,)) if points is None else np.ascontiguousarray(points, np.float64)
    if p.shape != m.shape + (3,):
        raise ValueError(f"points {p.shape} do not match the mask {m.shape}")
    edges, length = _grid_edges(p, m)
    return edges if points is None else (edges, length)


def lone_neighbours(points: np.ndarray, cand: np.ndarray, ok: np.ndarray, k: int = 8):
    """Normals and 3-D neighbour pairs for candidate pixels the pixel grid leaves alone.

    A face seen nearly edge-on keeps few returns: many of its pixels have no valid pixel
    neighbour on a row or a column, so the grid gives them no normal and no edge. Those
    ``lone`` pixels (``cand`` and not ``ok``) get a normal from the principal axes of their
    ``k`` nearest candidate points in 3-D (turned towards the camera) and an edge to each
    of those neighbours. The neighbours are searched on a cell grid
    (:func:`_tree_order_knn`); scipy's ``cKDTree`` over all candidates, which costs more
    to build than all the queries, is built only where equal distances leave the grid's
    answer unproven.

    Parameters
    ----------
    points : numpy.ndarray
        N x 3 (the flattened scan).
    cand, ok : numpy.ndarray
        bool, N: candidate object points, and those with a grid normal.

    Returns
    -------
    lone : numpy.ndarray
        Flat indices of the lone points that got a normal.
    normals : numpy.ndarray
        Their normals (len(lone) x 3).
    edges : numpy.ndarray
        E x 2 flat indices, each pair once.
    """
    from scipy.spatial import cKDTree

    ci = np.flatnonzero(cand)
    lone = np.flatnonzero(cand & ~ok)
    if len(lone) == 0 or len(ci) <= k:
        return lone[:0], np.zeros((0, 3)), np.zeros((0, 2), np.int64)
    points = np.ascontiguousarray(points, np.float64)
    nb = _tree_order_knn(points, ci, lone, k)
    if nb is None:
        _, nb = cKDTree(points[ci]).query(points[lone], k=k + 1)
        nb = ci[nb[:, 1:]]
    n = _lone_normals(points, lone, nb)
    return lone, n, unique_pairs(np.repeat(lone, k), nb.ravel())


def _lone_normals(points, lone, nb):
    """Normals of ``points[lone]`` from their neighbours ``points[nb]`` (rows), towards the camera."""
    q = points[nb] - points[nb].mean(axis=1, keepdims=True)
    _, vec = np.linalg.eigh(np.einsum("nki,nkj->nij", q, q))
    n = vec[:, :, 0]
    n[np.einsum("ij,ij->i", n, points[lone]) > 0] *= -1
    return n


def _tree_order_knn(points, ci, lone, k, max_orders: int = 720):
    """The ``k`` nearest candidates ``ci`` of each lone point (itself left out) as
    :func:`lone_neighbours` takes them from scipy's ``cKDTree``, found on a grid
    (:func:`_grid_knn`) instead of building the tree; ``None`` where that cannot be vouched for.

    With no two of a point's ``k + 2`` nearest equally far, the grid's answer is the tree's,
    order included. Real sensors' quantized depth makes equal distances common, and which of
    two equal neighbours a k-d tree lists first depends on how it was built. The *set* is
    still the tree's when the tie lies inside the ``k`` nearest (not at the point itself or
    at the ``k``-th), and the edges do not depend on the order; the normal could, through
    rounding, so every order of the tied neighbours is tried and the answer is accepted only
    when all give the same normal to the last bit.
    """
    nb, dist, status = _grid_knn(points, ci, lone, k + 2)
    if (status == 2).any():
        return None
    nb = nb[:, 1:k + 1]
    tied = np.flatnonzero(status == 1)
    if len(tied):
        import itertools

        rows, owner = [], []
        for t in tied:
            d, runs, u = dist[t, 1:k + 1], [], 0
            while u < k:                        # runs of (nearly) equal distances
                v = u
                while v + 1 < k and _tied(d[v], d[v + 1]):
                    v += 1
                if v > u:
                    runs.append(range(u, v + 1))
                u = v + 1
            perms = [list(itertools.permutations(r)) for r in runs]
            if math.prod(len(p) for p in perms) > max_orders:
                return None
            for choice in itertools.product(*perms):
                order = np.arange(k)
                for r, p in zip(runs, choice):
                    order[list(r)] = p
                rows.append(nb[t, order])
                owner.append(t)
        owner = np.asarray(owner)
        normals = _lone_normals(points, lone[owner], np.asarray(rows))
        for t in tied:
            mine = normals[owner == t]
            if not (mine == mine[0]).all():
                return None
    return nb


@numba.njit(cache=True)
def _tied(a, b):  # pragma: no cover - compiled
    """Whether squared distances ``a <= b`` are (nearly) equal: the one rule by which
    :func:`_grid_knn` flags ties and :func:`_tree_order_knn` finds the runs it permutes."""
    return b <= a * (1 + 1e-9) + 1e-300


@numba.njit(cache=True)
def _grid_knn(pts, cand, query, m, max_cells=4_000_000):  # pragma: no cover - compiled
    """The ``m`` nearest of the points ``pts[cand]`` to each point ``pts[query]``, nearest
    first, searched in growing shells of cells of a grid over the candidates.

    Returns ``(nearest, dist, status)``: (Q, m) indices into ``pts`` and squared distances,
    and per query 0 when no two of the ``m`` are (nearly) equally far (then the ``m - 1``
    nearest are what any exact k-d tree returns, in its order), 1 when equal distances
    occur only among positions ``1 .. m - 2`` (the set of the ``m - 1`` nearest is still
    fixed, their order not), 2 otherwise (also for every query when the grid would be too
    fine or there are fewer than ``m`` candidates).
    """
    nq, n = len(query), len(cand)
    out = np.full((nq, m), -1, np.int64)
    dist = np.zeros((nq, m))
    status = np.full(nq, 2, np.int8)
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for t in range(n):
        for c in range(3):
            lo[c] = min(lo[c], pts[cand[t], c])
            hi[c] = max(hi[c], pts[cand[t], c])
    ext = hi - lo
    cell = max((max(ext[0], 1e-9) * max(ext[1], 1e-9) * max(ext[2], 1e-9) / max(n / 4.0, 1.0)) ** (1 / 3), 1e-6)
    dims = np.empty(3, np.int64)
    for c in range(3):
        dims[c] = int(ext[c] / cell) + 1
    ncell = dims[0] * dims[1] * dims[2]
    if n < m or ncell > max_cells:
        return out, dist, status
    start = np.zeros(ncell + 1, np.int64)          # the candidates sorted by cell (counting sort)
    key = np.empty(n, np.int64)
    for t in range(n):
        cx = min(int((pts[cand[t], 0] - lo[0]) / cell), dims[0] - 1)
        cy = min(int((pts[cand[t], 1] - lo[1]) / cell), dims[1] - 1)
        cz = min(int((pts[cand[t], 2] - lo[2]) / cell), dims[2] - 1)
        key[t] = (cx * dims[1] + cy) * dims[2] + cz
        start[key[t] + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    member = np.empty(n, np.int64)
    for t in range(n):
        member[fill[key[t]]] = cand[t]
        fill[key[t]] += 1
    bd = np.empty(m)
    bi = np.empty(m, np.int64)
    qc = np.empty(3, np.int64)
    for q in range(nq):
        x, y, z = pts[query[q], 0], pts[query[q], 1], pts[query[q], 2]
        for c in range(3):
            qc[c] = min(max(int((pts[query[q], c] - lo[c]) / cell), 0), dims[c] - 1)
        cnt, r = 0, 0
        while True:                                 # the shell of cells r steps away
            for cx in range(max(qc[0] - r, 0), min(qc[0] + r, dims[0] - 1) + 1):
                for cy in range(max(qc[1] - r, 0), min(qc[1] + r, dims[1] - 1) + 1):
                    side = abs(cx - qc[0]) == r or abs(cy - qc[1]) == r
                    for cz in range(max(qc[2] - r, 0), min(qc[2] + r, dims[2] - 1) + 1):
                        if not side and abs(cz - qc[2]) != r:
                            continue
                        k0 = (cx * dims[1] + cy) * dims[2] + cz
                        for s in range(start[k0], start[k0 + 1]):
                            j = member[s]
                            dx, dy, dz = pts[j, 0] - x, pts[j, 1] - y, pts[j, 2] - z
                            d = dx * dx + dy * dy + dz * dz
                            if cnt < m:
                                u = cnt
                                cnt += 1
                            elif d < bd[m - 1]:
                                u = m - 1
                            else:
                                continue
                            while u > 0 and bd[u - 1] > d:       # insertion into the sorted best
                                bd[u], bi[u] = bd[u - 1], bi[u - 1]
                                u -= 1
                            bd[u], bi[u] = d, j
            # every point not yet seen is more than (r - 0.01) cells away
            reach = (r - 0.01) * cell
            if (cnt == m and r > 0 and bd[m - 1] < reach * reach) or r > dims[0] + dims[1] + dims[2]:
                break
            r += 1
        if cnt < m:
            continue
        status[q] = 0
        for u in range(m - 1):
            if _tied(bd[u], bd[u + 1]):
                status[q] = 2 if u == 0 or u == m - 2 else max(status[q], 1)
        out[q], dist[q] = bi, bd
    return out, dist, status


def unique_pairs(i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Undirected pairs ``(i, j)`` as E x 2 ``(small, large)``, each once, no self-pairs.

    Neighbour queries return a pair from both ends (two points that find each other)
    and, for duplicated points, a point as its own neighbour.

    >>> unique_pairs(np.array([0, 1, 2, 2]), np.array([1, 0, 2, 0])).tolist()
    [[0, 1], [0, 2]]
    """
    e = np.sort(np.stack([i, j], axis=1), axis=1)
    e = e[e[:, 0] != e[:, 1]]
    if not len(e):
        return e
    base = int(e[:, 1].max()) + 1                 # one int64 key per pair: sorts as the rows do
    key = np.unique(e[:, 0].astype(np.int64) * base + e[:, 1])
    return np.stack([key // base, key % base], axis=1).astype(e.dtype, copy=False)


def knn_edges(points: np.ndarray, k: int = 8) -> np.ndarray:
    """k-nearest-neighbour pairs of an unorganized cloud (E x 2, each pair once)."""
    from scipy.spatial import cKDTree

    _, nb = cKDTree(points).query(points, k=k + 1)
    return unique_pairs(np.repeat(np.arange(len(points)), k), nb[:, 1:].ravel())


@numba.njit(cache=True)
def _find(parent, i):  # pragma: no cover - compiled
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@numba.njit(cache=True)
def _clusters(n, edges, min_points, min_report=1):  # pragma: no cover - compiled
    """Connected components of ``edges`` over ``n`` nodes, numbered by their smallest node.

    Nodes without an edge get -1, and so do components under ``min_points`` nodes.
    Returns the labels, the number of dropped components of at least ``min_report``
    nodes and the number of their nodes (smaller specks are dropped without a count).
    """
    parent = np.arange(n)
    touched = np.zeros(n, np.bool_)
    for e in range(edges.shape[0]):
        a, b = edges[e, 0], edges[e, 1]
        touched[a] = touched[b] = True
        ra, rb = _find(parent, a), _find(parent, b)
        if ra != rb:
            if ra < rb:
                parent[rb] = ra
            else:
                parent[ra] = rb
    comp = np.full(n, -1, np.int64)
    ids = np.full(n, -1, np.int64)
    count = 0
    for i in range(n):
        if touched[i]:
            r = _find(parent, i)
            if ids[r] == -1:
                ids[r] = count
                count += 1
            comp[i] = ids[r]
    size = np.zeros(count, np.int64)
    for i in range(n):
        if comp[i] >= 0:
            size[comp[i]] += 1
    remap = np.full(count, -1, np.int64)
    kept = 0
    dropped, dropped_points = 0, 0
    for c in range(count):
        if size[c] >= min_points:
            remap[c] = kept
            kept += 1
        elif size[c] >= min_report:
            dropped += 1
            dropped_points += size[c]
    for i in range(n):
        if comp[i] >= 0:
            comp[i] = remap[comp[i]]
    return comp, dropped, dropped_points


def _components(n: int, edges: np.ndarray) -> np.ndarray:
    g = coo_matrix((np.ones(len(edges), np.int8), (edges[:, 0], edges[:, 1])), shape=(n, n))
    return connected_components(g, directed=False)[1]


@numba.njit(cache=True)
def _csr_smoothness(n, edges, nrm):  # pragma: no cover - compiled
    """Adjacency of an undirected edge list (CSR, neighbours in edge order) and smoothness.

    Smoothness is 1 - the mean normal agreement of a node with its neighbours (0 on a
    perfect plane, 2 for a node without neighbours); seeds of step 1 are taken smoothest first.
    """
    deg = np.zeros(n + 1, np.int64)
    tot0 = np.zeros(n)
    tot1 = np.zeros(n)
    for e in range(edges.shape[0]):
        a, b = edges[e, 0], edges[e, 1]
        deg[a + 1] += 1
        deg[b + 1] += 1
        d = nrm[a, 0] * nrm[b, 0] + nrm[a, 1] * nrm[b, 1] + nrm[a, 2] * nrm[b, 2]
        tot0[a] += d
        tot1[b] += d
    indptr = np.cumsum(deg)
    fill = indptr[:-1].copy()
    indices = np.empty(2 * edges.shape[0], np.int64)
    for side in range(2):
        for e in range(edges.shape[0]):
            a, b = (edges[e, 0], edges[e, 1]) if side == 0 else (edges[e, 1], edges[e, 0])
            indices[fill[a]] = b
            fill[a] += 1
    smooth = np.empty(n)
    for i in range(n):
        c = indptr[i + 1] - indptr[i]
        smooth[i] = 1.0 - (tot0[i] + tot1[i]) / c if c > 0 else 2.0
    return indptr, indices, smooth


@numba.njit(cache=True)
def _grow(indptr, indices, pts, nrm, order, td2, cos_tn):  # pragma: no cover - compiled
    n = pts.shape[0]
    labels = np.full(n, -1, np.int64)
    queue = np.empty(n, np.int64)
    nxt = 0
    for s in order:
        if labels[s] != -1:
            continue
        labels[s] = nxt
        sx, sy, sz = nrm[s, 0], nrm[s, 1], nrm[s, 2]
        head, tail = 0, 1
        queue[0] = s
        while head < tail:
            h = queue[head]
            head += 1
            norm = math.sqrt(sx * sx + sy * sy + sz * sz)
            mx, my, mz = sx / norm, sy / norm, sz / norm
            for e in range(indptr[h], indptr[h + 1]):
                j = indices[e]
                if labels[j] != -1:
                    continue
                dx = pts[h, 0] - pts[j, 0]
                dy = pts[h, 1] - pts[j, 1]
                dz = pts[h, 2] - pts[j, 2]
                if dx * dx + dy * dy + dz * dz >= td2:
                    continue
                if mx * nrm[j, 0] + my * nrm[j, 1] + mz * nrm[j, 2] <= cos_tn:
                    continue
                labels[j] = nxt
                sx += nrm[j, 0]
                sy += nrm[j, 1]
                sz += nrm[j, 2]
                queue[tail] = j
                tail += 1
        nxt += 1
    return labels


@numba.njit(cache=True)
def stable_argsort(x):  # pragma: no cover - compiled
    """``numpy.argsort(x, kind="stable")`` of a float64 array, as int64, by a radix sort.

    The floats become unsigned keys in the same order (``-0.0`` equal to ``0.0``, NaN
    last, as numpy sorts them), sorted 11 bits at a time, each pass stable; numpy's stable
    sort of floats is a merge sort, several times slower on step 1's 40-100k seeds.

    >>> x = np.array([0.5, -0.0, np.nan, 0.0, -2.0, 0.5])
    >>> stable_argsort(x).tolist() == np.argsort(x, kind="stable").tolist()
    True
    """
    n = len(x)
    bits = x.view(np.uint64)
    key = np.empty(n, np.uint64)
    top = np.uint64(1) << np.uint64(63)
    ones = np.uint64(0xFFFFFFFFFFFFFFFF)
    for i in range(n):
        if x[i] != x[i]:
            key[i] = ones
        elif x[i] == 0.0:
            key[i] = top
        else:
            key[i] = (bits[i] ^ ones) if bits[i] & top else (bits[i] | top)
    order = np.arange(n)
    spare = np.empty(n, np.int64)
    count = np.empty(2049, np.int64)
    for shift in range(0, 64, 11):
        count[:] = 0
        sh = np.uint64(shift)
        for i in range(n):
            count[((key[order[i]] >> sh) & np.uint64(2047)) + 1] += 1
        for d in range(2048):
            count[d + 1] += count[d]
        for i in range(n):
            d = (key[order[i]] >> sh) & np.uint64(2047)
            spare[count[d]] = order[i]
            count[d] += 1
        order, spare = spare, order
    return order


def region_growing(pts: np.ndarray, nrm: np.ndarray, edges: np.ndarray, smoothness: np.ndarray | None = None,
                   t_d: float = 0.015, t_n_deg: float = 25.0) -> np.ndarray:
    """Step 1 (Eq. 1): region growing over the neighbour graph ``edges`` of ``pts``.

    Parameters
    ----------
    pts, nrm : (N, 3) points and unit normals.
    edges : (E, 2) neighbour pairs.
    smoothness : (N,) seeds are taken in increasing order of this; by default 1 - the mean
        normal agreement with the neighbours (smoothest first).
    t_d : distance threshold between the attention point and its neighbour (metres).
    t_n_deg : largest angle between a neighbour's normal and the segment's mean normal.

    Returns
    -------
    (N,) int labels 0..S-1.
    """
    n = len(pts)
    if n == 0:
        return np.zeros(0, np.int64)
    indptr, indices, smooth = _csr_smoothness(n, np.ascontiguousarray(edges, np.int64),
                                              np.ascontiguousarray(nrm, np.float64))
    order = stable_argsort(np.ascontiguousarray(smooth if smoothness is None else smoothness, np.float64))
    return _grow(indptr, indices, np.ascontiguousarray(pts, np.float64), np.ascontiguousarray(nrm, np.float64),
                 order, t_d * t_d, math.cos(math.radians(t_n_deg)))


def merge_segments(labels: np.ndarray, nrm: np.ndarray, edges: np.ndarray, boundary_angle: float = 10.0,
                   merge_ratio: float = 0.6, min_boundary_pairs: int = 4, min_segment_points: int = 30):
    """Step 2: merge adjacent segments whose boundary normals mostly agree; absorb tiny segments.

    Parameters
    ----------
    labels : (N,) step-1 labels (-1 = none).
    nrm : (N, 3) unit normals.
    edges : (E, 2) neighbour pairs (only pairs that step 1 could have joined by distance).
    boundary_angle : two boundary points agree when their normals differ by less (degrees).
    merge_ratio : share of agreeing boundary pairs needed to merge.

    Returns
    -------
    (N,) relabelled 0..S'-1 (-1 stays -1).
    """
    labels = np.asarray(labels)
    n_seg = int(labels.max()) + 1 if labels.size and labels.max() >= 0 else 0
    if n_seg == 0:
        return labels.copy()
    la, lb = labels[edges[:, 0]], labels[edges[:, 1]]
    cross = (la != lb) & (la >= 0) & (lb >= 0)
    a, b = np.minimum(la, lb)[cross], np.maximum(la, lb)[cross]
    agree = np.einsum("ij,ij->i", nrm[edges[cross, 0]], nrm[edges[cross, 1]]) > math.cos(math.radians(boundary_angle))
    key = a * n_seg + b
    uk, inv = np.unique(key, return_inverse=True)
    total = np.bincount(inv)
    good = np.bincount(inv, weights=agree)
    pa, pb = uk // n_seg, uk % n_seg
    join = (total >= min_boundary_pairs) & (good >= merge_ratio * total)
    merged = _components(n_seg, np.stack([pa[join], pb[join]], axis=1)) if join.any() else np.arange(n_seg)
    _, relabel = np.unique(merged, return_inverse=True)
    out = np.full(labels.shape, -1, np.int64)
    out[labels >= 0] = relabel[labels[labels >= 0]]
    return absorb_fragments(out, edges, min_segment_points)


@numba.njit(cache=True)
def _absorb(labels, edges, free, rounds):  # pragma: no cover - compiled
    """:func:`absorb_fragments`' rounds, in place: in each round, first along every edge
    ``(a, b)`` then along every ``(b, a)``, a point ``x`` still ``free`` at the start of that
    sweep takes the label of a neighbour ``y`` that was settled (not free, labelled) then;
    where several neighbours qualify, the last edge's wins."""
    keep = np.zeros(edges.shape[0], np.bool_)            # only edges at a free point can move a label
    for e in range(edges.shape[0]):
        keep[e] = free[edges[e, 0]] or free[edges[e, 1]]
    near = edges[keep]
    took = np.zeros(len(free), np.bool_)
    for _ in range(rounds):
        if not free.any():
            break
        moved = False
        for side in range(2):
            for e in range(near.shape[0]):
                x, y = (near[e, 0], near[e, 1]) if side == 0 else (near[e, 1], near[e, 0])
                if free[x] and not free[y] and labels[y] >= 0:
                    labels[x] = labels[y]
                    took[x] = True
            for e in range(near.shape[0]):                   # settled only after the sweep
                x = near[e, 0] if side == 0 else near[e, 1]
                if took[x]:
                    free[x] = False
                    took[x] = False
                    moved = True
        if not moved:
            break


def dense_ranks(values: np.ndarray) -> np.ndarray:
    """Rank of each non-negative integer among the distinct ``values``: ``np.unique(values, return_inverse=True)[1]``
    in time linear in ``len(values) + values.max()`` (no sort).

    >>> dense_ranks(np.array([7, 2, 7, 5])).tolist()
    [2, 0, 2, 1]
    """
    values = np.asarray(values)
    if not values.size:
        return np.zeros(0, np.int64)
    present = np.zeros(int(values.max()) + 1, bool)
    present[values] = True
    return (np.cumsum(present) - 1)[values]


def absorb_fragments(labels: np.ndarray, edges: np.ndarray, min_points: int = 30, rounds: int = 10) -> np.ndarray:
    """Hand the points of segments under ``min_points`` to the neighbouring large segments.

    Large-segment labels spread over the neighbour graph, one ring per round, into the
    points of small segments (rims of surfaces where normals are blurred, noise specks).
    Points no large segment reaches keep their small segment. Labels are renumbered.
    """
    labels = np.asarray(labels).copy()
    if not (labels >= 0).any():
        return labels
    size = np.bincount(labels[labels >= 0])
    small = (labels >= 0) & (size[np.maximum(labels, 0)] < min_points)
    if small.any():
        _absorb(labels, np.ascontiguousarray(edges, np.int64), small, rounds)
    labels[labels >= 0] = dense_ranks(labels[labels >= 0])
    return labels


# ----------------------------------------------------------------------------- pipeline

class _Clock:
    """Adds the seconds since the previous call to ``timings[stage]`` (no-op without a dict)."""

    def __init__(self, timings):
        import time

        self._time, self.timings = time.perf_counter, timings
        self.t = self._time()

    def __call__(self, stage: str) -> None:
        if self.timings is not None:
            now = self._time()
            self.timings[stage] = self.timings.get(stage, 0.0) + now - self.t
            self.t = now


@numba.njit(cache=True)
def _within_one(edges, labels):  # pragma: no cover - compiled
    """Which edges join two points of one label (``labels >= 0``): one pass, no gathered copies."""
    out = np.empty(edges.shape[0], np.bool_)
    for e in range(edges.shape[0]):
        a = labels[edges[e, 0]]
        out[e] = a >= 0 and a == labels[edges[e, 1]]
    return out


def _empty(shape, normals, plane, support, notes) -> Segmentation:
    minus = np.full(shape, -1, np.int32)
    return Segmentation(minus, minus.copy(), minus.copy(), normals, plane, support, notes)


def _split_by_convexity(pts, nrm, le, lab1, obj, members, cfg, plane=None):
    """Objects re-made from the step-1 segments joined across convex or smooth connections.

    The step-1 segments (small ones absorbed by their neighbours) are the pieces; with
    ``plane`` (the split ``"convexity+stacks"``) pieces of stacked objects are first cut
    at their contact height (:func:`repro.object_split.stacked_groups`). Returns
    the new object of every point (groups under ``min_object_points`` points dropped,
    numbered by their first pixel like Euclidean clusters), the step-1 labels (cut where a
    small fragment straddles two new objects; none on dropped points) and the edges
    inside one new object.
    """
    from .object_split import convex_groups, stacked_groups

    pieces = absorb_fragments(lab1, le, cfg.min_segment_points)
    if plane is None:
        group = convex_groups(pts, nrm, le, pieces, cfg.convex_radius, cfg.convex_smooth_angle,
                              cfg.min_boundary_pairs)
    else:
        pieces, group = stacked_groups(pts, nrm, le, pieces, plane, cfg.convex_radius, cfg.convex_smooth_angle,
                                       cfg.min_boundary_pairs, cfg.min_segment_points)
    new = np.where(pieces >= 0, group[np.maximum(pieces, 0)], -1)
    size = np.bincount(new[new >= 0], minlength=len(group))
    new[(new >= 0) & (size[np.maximum(new, 0)] < cfg.min_object_points)] = -1
    ids, first = np.unique(new[new >= 0], return_index=True)
    rank = np.full(len(group), -1, np.int64)
    rank[ids[np.argsort(first)]] = np.arange(len(ids))
    new = np.where(new >= 0, rank[np.maximum(new, 0)], -1)
    out = np.full(len(obj), -1, obj.dtype)
    out[members] = new
    keep = (lab1 >= 0) & (new >= 0)
    lab = np.full(len(lab1), -1, np.int64)
    if keep.any():
        lab[keep] = dense_ranks(lab1[keep].astype(np.int64) * (len(ids) + 1) + new[keep])
    return out, lab, le[_within_one(le, new)]


def segment(scan: Scan, cfg: SegmentationConfig = SegmentationConfig(), timings: dict | None = None) -> Segmentation:
    """Support removal, object split, step 1 and step 2 for one scan.

    Works on organized (H x W x 3) and unorganized (N x 3) clouds, simulated or real.
    Pass a dict as ``timings`` to get the seconds spent per stage.

    Raises
    ------
    SegmentationError
        No valid point, or no support plane.

    Examples
    --------
    >>> from repro.scene import SceneConfig, simulate
    >>> seg = segment(simulate(0, SceneConfig(n_objects=3)))
    >>> seg.n_objects
    3
    """
    table = _REUSED.table
    if table is None or timings is not None:
        return _segment(scan, cfg, timings)
    k = (id(scan.points), cfg)
    hit = table.get(k)
    if hit is None or hit[0] is not scan.points:
        hit = table[k] = (scan.points, _read_only(_segment(scan, cfg, None)))
    else:
        for m in hit[1].warnings:
            warnings.warn(m, SegmentationWarning, stacklevel=2)
    return hit[1]


_REUSED = ReuseScope()


@contextlib.contextmanager
def reused_segmentations():
    """Within this context :func:`segment` computes each (scan, configuration) once and hands back the same,
    read-only result on every later call (its warnings issued again).

    For experiments that score many methods on the same scans (chapter 9 segments each
    real scan some ten times otherwise). A scan is known by its ``points`` array, which the
    context holds on to until it ends; the results are the ones a fresh call gives, since
    :func:`segment` is deterministic.

    >>> from repro.scene import SceneConfig, simulate
    >>> scan = simulate(0, SceneConfig(n_objects=2))
    >>> with reused_segmentations():
    ...     segment(scan) is segment(scan)
    True
    """
    with _REUSED.active():
        yield


def _read_only(seg: Segmentation) -> Segmentation:
    for a in (seg.object_label, seg.segment_label, seg.step1_label, seg.normals, seg.plane, seg.support):
        if isinstance(a, np.ndarray):
            a.setflags(write=False)
    return seg


def _segment(scan: Scan, cfg: SegmentationConfig, timings: dict | None) -> Segmentation:
    """:func:`segment`, computed."""
    pts = np.asarray(scan.points, np.float64)
    shape = pts.shape[:-1]
    flat = pts.reshape(-1, 3)
    with np.errstate(invalid="ignore", over="ignore"):   # NaN or inf in any coordinate (column by
        valid = np.isfinite(flat[:, 0] + flat[:, 1] + flat[:, 2])   # column: numpy's rows of 3 are slow)
    if not valid.any():
        raise SegmentationError("the scan holds no valid (finite) point")
    finite = np.flatnonzero(valid)          # indices: copying every valid point costs more than the samples
    problem = units_problem(flat, rows=finite)
    if problem:
        raise SegmentationError(problem)
    notes: list[str] = []
    clock = _Clock(timings)
    plane = fit_support_plane(flat, cfg, rows=finite)
    clock("support plane")
    with np.errstate(invalid="ignore"):
        height = flat @ plane[:3] + plane[3]
    support = valid & (height < cfg.plane_distance)
    cand = valid & (height >= cfg.plane_distance) & (height < cfg.max_object_height)
    if scan.organized:
        normals = grid_normals(pts, cand.reshape(shape), cfg.normal_radius_px).reshape(-1, 3)
        ok = ~np.isnan(normals[:, 0])
        edges, length = grid_edges(ok.reshape(shape), pts)
        if cfg.lone_knn:
            lone, n_lone, e_lone = lone_neighbours(flat, cand, ok, cfg.lone_knn)
            normals[lone] = n_lone
            edges = np.concatenate([edges, e_lone])
            length = np.concatenate([length, np.linalg.norm(flat[e_lone[:, 0]] - flat[e_lone[:, 1]], axis=1)])
    else:
        normals = np.full(flat.shape, np.nan)
        ci = np.flatnonzero(cand)
        if len(ci) > cfg.knn:
            normals[ci] = knn_normals(flat[ci], cfg.knn)
            edges = ci[knn_edges(flat[ci], min(cfg.knn, len(ci) - 1))]
        else:
            edges = np.zeros((0, 2), np.int64)
        ok = np.all(np.isfinite(normals), axis=1)
        edges = edges[ok[edges[:, 0]] & ok[edges[:, 1]]]
        length = np.linalg.norm(flat[edges[:, 0]] - flat[edges[:, 1]], axis=1)
    clock("normals and neighbours")
    # Objects: Euclidean clustering = connected components of short neighbour edges,
    # numbered by their first pixel.
    obj, n_dropped, n_dropped_points = _clusters(len(flat), np.ascontiguousarray(edges[length < cfg.cluster_distance]),
                                                 cfg.min_object_points, MIN_REPORTED_CLUSTER)
    if n_dropped:
        notes.append(f"dropped {n_dropped} cluster(s) under {cfg.min_object_points} points "
                     f"({n_dropped_points} points)")
    clock("objects")
    if obj.max() < 0:
        notes.append("no object above the support plane")
        for m in notes:
            warnings.warn(m, SegmentationWarning, stacklevel=2)
        return _empty(shape, normals.reshape(shape + (3,)), plane, support.reshape(shape), notes)
    # Steps 1 and 2 run on the object points, over edges inside one object.
    e = edges[(length < cfg.t_d) & _within_one(edges, obj)]
    members = np.flatnonzero(obj >= 0)
    position = np.full(len(flat), -1, np.int64)
    position[members] = np.arange(len(members))
    le = position[e]
    nrm = normals[members]
    lab1 = region_growing(flat[members], nrm, le, None, cfg.t_d, cfg.t_n)
    clock("step 1")
    if cfg.object_split in ("convexity", "convexity+stacks"):
        obj, lab1, le = _split_by_convexity(flat[members], nrm, le, lab1, obj, members, cfg,
                                            plane if cfg.object_split == "convexity+stacks" else None)
        clock("convexity split")
    lab2 = merge_segments(lab1, nrm, le, cfg.boundary_angle, cfg.merge_ratio, cfg.min_boundary_pairs,
                          cfg.min_segment_points) if cfg.step2 else lab1
    clock("step 2")
    s1 = np.full(len(flat), -1, np.int32)
    s2 = np.full(len(flat), -1, np.int32)
    s1[members], s2[members] = lab1, lab2
    for m in notes:
        warnings.warn(m, SegmentationWarning, stacklevel=2)
    return Segmentation(obj.astype(np.int32).reshape(shape), s2.reshape(shape), s1.reshape(shape),
                        normals.reshape(shape + (3,)), plane, support.reshape(shape), notes)


def save_segmentation(seg: Segmentation, path) -> None:
    """Write ``object_label`` and ``segment_label`` (and the step-1 labels, plane) as ``.npz``."""
    from pathlib import Path

    from .cache import write_atomic

    arrays = {"object_label": seg.object_label.astype(np.int32), "segment_label": seg.segment_label.astype(np.int32),
              "step1_label": seg.step1_label.astype(np.int32)}
    if seg.plane is not None:
        arrays["support_plane"] = np.asarray(seg.plane, np.float64)

    def write(tmp):
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **arrays)

    write_atomic(Path(path), write)
