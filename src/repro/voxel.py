"""Voxelization of one surface segment into the network's N^3 binary occupancy grid.

The paper (Sec. 3.3) feeds 3D ShapeNets with N = 30 voxels a side; as in 3D ShapeNets
(Wu et al. 2015) the shape fills a 24^3 core and 3 empty voxels pad each side.

Normalization (our choice; the paper does not say):

1. **Centre**: the midpoint of the segment's extent along its principal axes goes to the
   grid centre (translation invariance).
2. **Orientation**: the principal axes of the points (PCA) become the grid axes, largest
   spread first; the third axis (least spread: the surface's mean normal for a flat or
   gently curved patch) is turned towards the camera, and the first two get the sign
   that makes the third central moment positive (a repeatable choice for asymmetric
   outlines). Surface type does not depend on how a segment lies in the camera frame, so
   removing the pose leaves the network only the shape to learn.
3. **Scale**: one uniform factor maps the largest extent to the core's 24 voxels, so the
   aspect ratio survives (a disk stays round, a long rectangle long) and size does not
   matter (scale invariance).

A voxel is 1 when at least one point falls into it.
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class VoxelConfig:
    """Grid size: ``n`` voxels a side, of which ``pad`` on each side stay empty (paper: 30, 3)."""

    n: int = 30
    pad: int = 3

    def __post_init__(self) -> None:
        if self.n < 4 or self.pad < 0 or self.n - 2 * self.pad < 2:
            raise ValueError(f"need n >= 4 and a core of at least 2 voxels, got n={self.n}, pad={self.pad}")

    @property
    def core(self) -> int:
        """Voxels a side that the shape may fill."""
        return self.n - 2 * self.pad


def canonical_frame(points: np.ndarray, view_dir=None):
    """Principal axes (rows of a 3 x 3 rotation) and the centre of a segment's points.

    ``view_dir`` points from the camera to the segment (default: from the origin to the
    centroid); the third axis is turned against it, i.e. towards the camera.
    """
    p = np.asarray(points, np.float64)
    c = p.mean(axis=0)
    q = p - c
    cov = q.T @ q / max(len(p) - 1, 1)
    w, v = np.linalg.eigh(cov)
    R = v[:, ::-1].T.copy()                       # rows: largest, middle, smallest spread
    view = c if view_dir is None else np.asarray(view_dir, float)
    if R[2] @ view > 0:
        R[2] *= -1
    proj = q @ R.T
    for i in (0, 1):
        x = proj[:, i]
        if np.dot(x * x, x) < 0:                  # third central moment (x**3 is much slower)
            R[i] *= -1
    if np.linalg.det(R) < 0:                      # keep a proper rotation: flip the free axis
        R[1] *= -1
    hi, lo = column_extremes(q @ R.T)
    centre = c + R.T @ ((hi + lo) / 2)
    return R, centre


def column_extremes(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(a.max(0), a.min(0))`` of an (N, K) array with few columns, column by column.

    The same values: numpy's axis-0 reductions of a thin array run its slow short loop
    (10x slower here on 4000 x 3).

    >>> column_extremes(np.array([[0.0, 5.0], [2.0, -1.0]]))
    (array([2., 5.]), array([ 0., -1.]))
    """
    a = np.asarray(a)
    return (np.array([a[:, k].max() for k in range(a.shape[1])]),
            np.array([a[:, k].min() for k in range(a.shape[1])]))


def voxelize(points: np.ndarray, cfg: VoxelConfig = VoxelConfig(), view_dir=None) -> np.ndarray:
    """Binary occupancy grid ``(n, n, n)`` uint8 of a segment's points (camera frame, metres).

    Raises
    ------
    ValueError
        Fewer than 3 finite points.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> square = np.c_[rng.uniform(-0.05, 0.05, (500, 2)), np.full(500, 1.0)]
    >>> g = voxelize(square)
    >>> g.shape, int(g[:, :, 14].sum()) == int(g.sum())        # a flat patch fills one layer
    ((30, 30, 30), True)
    """
    p = np.asarray(points, np.float64)
    finite = np.isfinite(p)
    if not finite.all():
        p = p[finite[:, 0] & finite[:, 1] & finite[:, 2]]
    if len(p) < 3:
        raise ValueError(f"a segment needs at least 3 finite points to voxelize, got {len(p)}")
    R, centre = canonical_frame(p, view_dir)
    q = (p - centre) @ R.T
    hi, lo = column_extremes(q)
    extent = (hi - lo).max()
    scale = (cfg.core - 1e-6) / extent if extent > 0 else 1.0
    # x, y: the extent's midpoint on the grid centre; z (the thin axis of most surfaces):
    # on the middle of a voxel, so a flat patch never straddles a voxel boundary.
    idx = np.floor(q * scale + np.array([cfg.n / 2, cfg.n / 2, cfg.n / 2 - 0.5])).astype(np.int64)
    idx = np.clip(idx, cfg.pad, cfg.n - cfg.pad - 1)
    grid = np.zeros((cfg.n,) * 3, np.uint8)
    grid[idx[:, 0], idx[:, 1], idx[:, 2]] = 1
    return grid


def voxelize_segments(points: np.ndarray, labels: np.ndarray, cfg: VoxelConfig = VoxelConfig(),
                      min_points: int = 30):
    """Voxel grids of every segment of a scan with at least ``min_points`` points.

    Parameters
    ----------
    points : (..., 3) camera-frame points (organized or not).
    labels : (...) segment labels, -1 = none.

    Returns
    -------
    ids : (S,) int segment labels, in increasing order.
    grids : (S, n, n, n) uint8.
    """
    p = np.asarray(points).reshape(-1, 3)
    lab = np.asarray(labels).ravel()
    m = lab >= 0
    if not m.any():
        return np.zeros(0, np.int64), np.zeros((0,) + (cfg.n,) * 3, np.uint8)
    order = np.argsort(lab[m], kind="stable")
    pts, lab_sorted = p[m][order], lab[m][order]
    ids, start, counts = np.unique(lab_sorted, return_index=True, return_counts=True)
    keep = counts >= min_points
    grids = [voxelize(pts[s:s + c], cfg) for s, c, k in zip(start, counts, keep) if k]
    grids = np.stack(grids) if grids else np.zeros((0,) + (cfg.n,) * 3, np.uint8)
    return ids[keep].astype(np.int64), grids
