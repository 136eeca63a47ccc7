"""Size and pose of the chosen object primitive from its points and the support plane.

A single view shows one side of an object. The support plane closes the unseen side:
every object rests on it, so a box reaches down to it, a cylinder stands on it or lies
on it, a sphere touches it. All fits work in a *support frame*: ``up`` is the plane's
normal (towards the camera's side), heights are measured from the plane.

* **Hexahedron**: the points projected onto the plane give the footprint as the
  minimum-area rectangle of their convex hull (edges from the 1st to 99th percentile, to
  shrug off noise); the height is the 99th percentile of the point heights.
* **Cylinder**: two hypotheses, standing (axis = up) and lying (axis in the plane, found
  as the in-plane direction the side's normals are perpendicular to); each is fitted by
  linear (algebraic) least squares with its circle standing on or touching the plane,
  and the one with the smaller residual wins.
* **Sphere**: algebraic least squares for centre and radius with the sphere touching the
  plane (centre height = radius).

The algebraic fits are refitted once or twice without points more than three robust
standard deviations off (noise specks, pixels of the desk at the object's foot).

Frames and units: camera frame, metres.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from .primitives import ObjectPrimitive


class FitError(ValueError):
    """Too few points (or a degenerate point set) to fit a primitive."""


@dataclasses.dataclass(frozen=True, eq=False)
class Fit:
    """A fitted primitive in the camera frame.

    ``rotation`` columns are the primitive's own axes (a box's edges; a cylinder's axis is
    the third column; a sphere's frame is the support frame); ``extents`` are full
    lengths along them (cylinder: diameter, diameter, length; sphere: the diameter three
    times). ``residual`` is the RMS distance of the points from the fitted surface.
    """

    primitive: ObjectPrimitive
    center: np.ndarray
    rotation: np.ndarray
    extents: np.ndarray
    residual: float
    detail: dict = dataclasses.field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-friendly form (the ``fit`` object of ``repro approximate``)."""
        d = {"type": ObjectPrimitive(self.primitive).label, "center": [float(x) for x in self.center],
             "rotation": np.asarray(self.rotation).round(6).tolist(),
             "extents": [float(x) for x in self.extents], "residual": float(self.residual)}
        if self.primitive == ObjectPrimitive.CYLINDER:
            d.update(axis=[float(x) for x in self.rotation[:, 2]], radius=float(self.extents[0] / 2),
                     length=float(self.extents[2]), pose=self.detail.get("pose", ""))
        elif self.primitive == ObjectPrimitive.SPHERE:
            d.update(radius=float(self.extents[0] / 2))
        return d

    def corners(self) -> np.ndarray:
        """The 8 corners of the fitted shape's bounding box (camera frame)."""
        s = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
        return (s * self.extents / 2) @ self.rotation.T + self.center


def cross3(a, b) -> np.ndarray:
    """Cross product of two 3-vectors (``np.cross`` costs ~15 us of overhead per call)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def support_frame(plane: np.ndarray):
    """Orthonormal ``(e1, e2, up)`` of a plane ``(n, c)`` (rows), ``up`` = its unit normal."""
    up = np.asarray(plane[:3], float)
    up = up / np.linalg.norm(up)
    helper = np.array([1.0, 0, 0]) if abs(up[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = cross3(up, helper)
    e1 /= np.linalg.norm(e1)
    return np.stack([e1, cross3(up, e1), up])


def _to_support(points, plane):
    F = support_frame(plane)
    q = np.asarray(points, float) @ F.T
    q[:, 2] += plane[3] / np.linalg.norm(plane[:3])       # height above the plane
    return F, q


def _from_support(F, plane, q):
    q = np.array(q, float)
    q[..., 2] -= plane[3] / np.linalg.norm(plane[:3])
    return q @ F


def percentiles(x: np.ndarray, qs) -> list:
    """``[np.percentile(x, q) for q in qs]`` of a 1-D finite array, bit for bit, from one partition.

    NumPy's linear method (the default): the order statistics either side of the virtual index
    ``(n - 1) q / 100``, interpolated as NumPy's ``_lerp`` does. ``np.percentile`` costs ~40 us a
    call on a few thousand points, most of it overhead; fitting calls it several times per object.
    """
    x = np.asarray(x, np.float64)
    n = len(x)
    spec = []
    for q in qs:
        vi = (n - 1) * (q / 100)
        lo = math.floor(vi)
        spec.append((lo, min(lo + 1, n - 1), vi - lo))
    part = np.partition(x, sorted({k for lo, hi, _ in spec for k in (lo, hi)}))
    out = []
    for lo, hi, g in spec:
        a, b = part[lo], part[hi]
        d = b - a
        out.append(float(b - d * (1 - g)) if g >= 0.5 else float(a + d * g))
    return out


def median(x: np.ndarray) -> float:
    """``np.median`` of a 1-D finite array, bit for bit, from one partition (see :func:`percentiles`)."""
    x = np.asarray(x, np.float64)
    h = len(x) // 2
    if len(x) % 2:
        return float(np.partition(x, h)[h])
    p = np.partition(x, [h - 1, h])
    return float((p[h - 1] + p[h]) / 2)


def _min_area_rect(xy: np.ndarray, lo: float = 1.0, hi: float = 99.0):
    """Minimum-area rectangle: ``(centre 2-vector, axis angle, (length, width))`` with percentile edges."""
    try:
        hull = xy[ConvexHull(xy).vertices]
    except QhullError as e:
        raise FitError(f"degenerate footprint ({len(xy)} points on a line?)") from e
    edges = np.diff(np.vstack([hull, hull[:1]]), axis=0)
    angles = np.unique(np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2))
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]      # every edge direction at once
    u, v = hull[:, 0] * c + hull[:, 1] * s, hull[:, 1] * c - hull[:, 0] * s
    a = float(angles[np.argmin((u.max(1) - u.min(1)) * (v.max(1) - v.min(1)))])
    R = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
    r = xy @ R.T
    (lo0, hi0), (lo1, hi1) = percentiles(r[:, 0], (lo, hi)), percentiles(r[:, 1], (lo, hi))
    p_lo, p_hi = np.array([lo0, lo1]), np.array([hi0, hi1])
    centre = R.T @ ((p_lo + p_hi) / 2)
    return centre, a, p_hi - p_lo


def fit_hexahedron(points: np.ndarray, plane: np.ndarray) -> Fit:
    """Box resting on ``plane``: footprint rectangle from the projected points, height from the top."""
    F, q = _to_support(points, plane)
    centre, a, (l1, l2) = _min_area_rect(q[:, :2])
    h = percentiles(q[:, 2], (99,))[0]
    if h <= 0:
        raise FitError("the points lie below the support plane")
    u = np.array([math.cos(a), math.sin(a), 0.0])
    v = np.array([-math.sin(a), math.cos(a), 0.0])
    c = _from_support(F, plane, [centre[0], centre[1], h / 2])
    R = np.stack([u @ F, v @ F, F[2]], axis=1)
    ext = np.array([l1, l2, h])
    # residual: distance to the nearest visible face (top or sides)
    local = (np.asarray(points, float) - c) @ R
    d = np.min(np.abs(np.abs(local) - ext / 2), axis=1)
    return Fit(ObjectPrimitive.HEXAHEDRON, c, R, ext, float(np.sqrt(np.mean(d ** 2))))


def _linear_fit(A, b, residual, rounds: int = 2):
    """Least squares ``A x = b``, refitted without points whose ``residual(x)`` exceeds 3 robust sigmas."""
    keep = np.ones(len(b), bool)
    x = np.linalg.lstsq(A, b, rcond=None)[0]
    for _ in range(rounds):
        r = residual(x)
        sigma = 1.4826 * median(np.abs(r)) + 1e-6
        new = np.abs(r) < 3 * sigma
        if new.sum() < A.shape[1] + 2 or (new == keep).all():
            break
        keep = new
        x = np.linalg.lstsq(A[keep], b[keep], rcond=None)[0]
    return x, float(np.sqrt(np.mean(residual(x) ** 2)))


def _fit_sphere_q(q):
    """Sphere touching h = 0 (centre height = radius), algebraically: |p|^2 = 2 x x0 + 2 y y0 + 2 h r - (x0^2 + y0^2)."""
    A = np.c_[2 * q[:, 0], 2 * q[:, 1], 2 * q[:, 2], -np.ones(len(q))]
    b = (q ** 2).sum(1)

    def res(x):
        return np.sqrt((q[:, 0] - x[0]) ** 2 + (q[:, 1] - x[1]) ** 2 + (q[:, 2] - x[2]) ** 2) - x[2]

    x, rms = _linear_fit(A, b, res)
    return x[:3], rms


def fit_sphere(points: np.ndarray, plane: np.ndarray) -> Fit:
    """Sphere touching ``plane``: centre height equals the radius."""
    F, q = _to_support(points, plane)
    (x0, y0, r), rms = _fit_sphere_q(q)
    if not r > 0:
        raise FitError("sphere fit gave a non-positive radius")
    c = _from_support(F, plane, [x0, y0, r])
    return Fit(ObjectPrimitive.SPHERE, c, F.T.copy(), np.full(3, 2 * r), rms)


def _circle_resting(s, h):
    """Circle in the (s, h) plane touching h = 0, algebraically: ``(s0, r), rms``."""
    A = np.c_[2 * s, 2 * h, -np.ones(len(s))]
    b = s * s + h * h

    def res(x):
        return np.sqrt((s - x[0]) ** 2 + (h - x[1]) ** 2) - x[1]

    x, rms = _linear_fit(A, b, res)
    return x[:2], rms


def _circle(xy):
    """Circle through 2-D points (Kasa's algebraic fit): ``(x0, y0, r), rms``."""
    A = np.c_[2 * xy, np.ones(len(xy))]
    b = (xy ** 2).sum(1)

    def res(x):
        return np.hypot(xy[:, 0] - x[0], xy[:, 1] - x[1]) - np.sqrt(max(x[2] + x[0] ** 2 + x[1] ** 2, 0))

    x, rms = _linear_fit(A, b, res)
    return np.array([x[0], x[1], np.sqrt(max(x[2] + x[0] ** 2 + x[1] ** 2, 0))]), rms


NORMAL_WEIGHT = 0.05
"""Metres of score per unit of mean normal disagreement when the two cylinder poses are compared."""


def _normal_disagreement(observed: np.ndarray, predicted: np.ndarray) -> float:
    """Mean of ``1 - |cos|`` between observed and predicted normals (0: all agree, 1: all perpendicular)."""
    return float(np.mean(1.0 - np.abs(np.einsum("ij,ij->i", observed, predicted))))


def _lying_hypothesis(q, nq, axis2):
    """Score and shape of a cylinder lying with its axis along ``axis2`` (support-frame x, y), or ``None``."""
    across = np.array([-axis2[1], axis2[0]])
    t = q[:, :2] @ axis2
    s = q[:, :2] @ across
    cap = np.zeros(len(q), bool) if nq is None else np.abs(nq[:, :2] @ axis2) > 0.8
    if (~cap).sum() < 20:
        return None
    (s0, r_l), _ = _circle_resting(s[~cap], q[~cap, 2])
    if not r_l > 0:
        return None
    t_lo, t_hi = percentiles(t, (1, 99))
    rad = np.hypot(s - s0, q[:, 2] - r_l)
    d = np.where(cap, np.minimum(np.abs(t - t_lo), np.abs(t - t_hi)), np.abs(rad - r_l))
    n_err = 0.0
    if nq is not None:                  # radial about the lying axis, along the axis on the end disks
        radial = np.outer(s - s0, [*across, 0.0]) + np.outer(q[:, 2] - r_l, [0.0, 0.0, 1.0])
        pred = radial / np.maximum(np.linalg.norm(radial, axis=1), 1e-9)[:, None]
        pred[cap] = [axis2[0], axis2[1], 0.0]
        n_err = _normal_disagreement(nq, pred)
    centre2 = axis2 * (t_lo + t_hi) / 2 + across * s0
    return (float(np.sqrt(np.mean(d ** 2))) + NORMAL_WEIGHT * n_err, "lying",
            (np.array([centre2[0], centre2[1], r_l]), np.array([axis2[0], axis2[1], 0.0]), r_l, t_hi - t_lo))


def fit_cylinder(points: np.ndarray, plane: np.ndarray, normals: np.ndarray | None = None) -> Fit:
    """Cylinder standing or lying on ``plane`` (the better-fitting of the two).

    Each pose is scored by the RMS distance of the points from its surface plus, where
    normals are given, :data:`NORMAL_WEIGHT` times how much the observed normals disagree
    with the ones the pose predicts. Distances alone can confuse a standing cylinder with
    a fatter lying one whose curved side runs through the top disk; the normals of that
    disk point straight up, which only the standing pose predicts.
    """
    P = np.asarray(points, float)
    F, q = _to_support(P, plane)
    nq = None if normals is None else np.asarray(normals, float) @ F.T
    top_h = percentiles(q[:, 2], (99,))[0]
    candidates = []
    # Standing: axis = up. Side points have horizontal normals.
    side = np.ones(len(q), bool) if nq is None else np.abs(nq[:, 2]) < 0.6
    top = ~side
    if side.sum() >= 20:
        (x0, y0, r), _ = _circle(q[side, :2])
    else:                                                    # only the top disk seen
        x0, y0 = np.median(q[:, :2], axis=0)
        r = percentiles(np.hypot(q[:, 0] - x0, q[:, 1] - y0), (99,))[0]
    rho = np.hypot(q[:, 0] - x0, q[:, 1] - y0)
    d = np.where(top, np.abs(q[:, 2] - top_h), np.abs(rho - r))
    if nq is not None:                  # normals the hypothesis predicts: radial on the side, up on top
        pred = np.c_[(q[:, :2] - [x0, y0]) / np.maximum(rho, 1e-9)[:, None], np.zeros(len(q))]
        pred[top] = [0.0, 0.0, 1.0]
        n_err = _normal_disagreement(nq, pred)
    else:
        n_err = 0.0
    if r > 0:
        candidates.append((float(np.sqrt(np.mean(d ** 2))) + NORMAL_WEIGHT * n_err, "standing",
                           (np.array([x0, y0, top_h / 2]), np.array([0, 0, 1.0]), r, top_h)))
    # Lying: axis in the plane, perpendicular to the side normals' horizontal part. An end
    # disk's normals lie along the axis and can swing that estimate by 90 degrees, so both
    # in-plane eigenvectors start a hypothesis; each drops its end-disk points and re-estimates.
    if nq is not None:
        hn_all = nq[:, :2]
        flat = np.abs(nq[:, 2]) < 0.95
        if flat.sum() >= 10:
            _, v = np.linalg.eigh(hn_all[flat].T @ hn_all[flat])
            starts = [v[:, 0], v[:, 1]]
        else:
            starts = [np.array([1.0, 0.0])]
    else:
        _, v = np.linalg.eigh(np.cov(q[:, :2].T))
        starts = [v[:, 1]]
    lying = []
    for axis2 in starts:
        if nq is not None:
            keep = flat & (np.abs(hn_all @ axis2) <= 0.8)
            if keep.sum() >= 10:
                _, v2 = np.linalg.eigh(hn_all[keep].T @ hn_all[keep])
                axis2 = v2[:, 0]
        cand = _lying_hypothesis(q, nq, axis2)
        if cand is not None:
            lying.append(cand)
    if lying:
        candidates.append(min(lying, key=lambda x: x[0]))
    if not candidates:
        raise FitError("no cylinder hypothesis could be fitted")
    rms, pose, (c_q, a_q, r, length) = min(candidates, key=lambda x: x[0])
    axis = a_q @ F
    c = _from_support(F, plane, c_q)
    x = cross3(axis, F[2]) if pose == "lying" else F[0]
    x = x / np.linalg.norm(x)
    R = np.stack([x, cross3(axis, x), axis], axis=1)
    return Fit(ObjectPrimitive.CYLINDER, c, R, np.array([2 * r, 2 * r, length]), rms,
               {"pose": pose, "residuals": {p: float(e) for e, p, _ in candidates}})


MAX_FIT_POINTS = 1500
"""Least-squares fits use at most this many points (an even subsample): enough for millimetres."""


def fit_primitive(primitive, points: np.ndarray, plane: np.ndarray, normals: np.ndarray | None = None) -> Fit:
    """Fit ``primitive`` to an object's points (N x 3, camera frame) resting on ``plane``.

    Raises
    ------
    FitError
        Fewer than 10 finite points or a degenerate set.
    """
    P = np.asarray(points, float)
    ok = np.isfinite(P).all(1)
    if normals is not None:
        normals = np.asarray(normals, float)
        ok &= np.isfinite(normals).all(1)
        normals = normals[ok]
    P = P[ok]
    if len(P) < 10:
        raise FitError(f"need at least 10 points to fit a primitive, got {len(P)}")
    if len(P) > MAX_FIT_POINTS:
        take = np.linspace(0, len(P) - 1, MAX_FIT_POINTS).astype(int)
        P = P[take]
        normals = normals[take] if normals is not None else None
    prim = ObjectPrimitive(primitive)
    if prim == ObjectPrimitive.HEXAHEDRON:
        return fit_hexahedron(P, plane)
    if prim == ObjectPrimitive.SPHERE:
        return fit_sphere(P, plane)
    return fit_cylinder(P, plane, normals)


def sample_surface(fit: Fit, spacing: float = 0.006) -> np.ndarray:
    """Points on the fitted primitive's surface about ``spacing`` apart (camera frame): for drawing."""
    e, R, c = fit.extents, fit.rotation, fit.center
    pts = []
    if fit.primitive == ObjectPrimitive.HEXAHEDRON:
        for i in range(3):
            j, k = [a for a in range(3) if a != i]
            uj = np.arange(-e[j] / 2, e[j] / 2 + 1e-9, spacing)
            uk = np.arange(-e[k] / 2, e[k] / 2 + 1e-9, spacing)
            gj, gk = np.meshgrid(uj, uk)
            for sign in (-1, 1):
                local = np.zeros((gj.size, 3))
                local[:, i], local[:, j], local[:, k] = sign * e[i] / 2, gj.ravel(), gk.ravel()
                pts.append(local)
    elif fit.primitive == ObjectPrimitive.CYLINDER:
        r, half = e[0] / 2, e[2] / 2
        a = np.arange(0, 2 * np.pi, spacing / r)
        z = np.arange(-half, half + 1e-9, spacing)
        ga, gz = np.meshgrid(a, z)
        pts.append(np.c_[r * np.cos(ga.ravel()), r * np.sin(ga.ravel()), gz.ravel()])
        for rr in np.arange(spacing, r, spacing):
            aa = np.arange(0, 2 * np.pi, spacing / rr)
            for zz in (-half, half):
                pts.append(np.c_[rr * np.cos(aa), rr * np.sin(aa), np.full(len(aa), zz)])
    else:
        r = e[0] / 2
        n = max(int(4 * np.pi * r * r / spacing ** 2), 50)
        i = np.arange(n) + 0.5
        phi = np.arccos(1 - 2 * i / n)
        theta = np.pi * (1 + 5 ** 0.5) * i
        pts.append(r * np.c_[np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)])
    return np.concatenate(pts) @ R.T + c
