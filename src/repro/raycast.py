"""Exact ray intersection with the three object primitives and a plane.

These give the scanner its ground truth: depth, surface normal and *which face* of the
primitive a pixel sees are computed from the object's exact shape and pose, never
guessed from a rendered (tessellated) image.

Every function takes rays from the camera centre (the origin of the camera frame) with
directions whose z component is 1, so the returned ray parameter ``t`` equals depth.
Shapes live in their own frame: box centred with half extents ``h``; cylinder centred,
axis = local z, radius ``r``, half length ``hz``; sphere centred, radius ``r``.
"""

from __future__ import annotations

import numpy as np

BOX_FACES = ("+x", "-x", "+y", "-y", "+z", "-z")
"""Face index -> name for boxes (the face whose outward normal is that axis)."""
CYLINDER_FACES = ("side", "top", "bottom")
"""Face index -> name for cylinders (top = +z cap of the local frame)."""


def _to_local(T_cam_obj: np.ndarray, dirs: np.ndarray):
    R, t = T_cam_obj[:3, :3], T_cam_obj[:3, 3]
    o = -R.T @ t                       # camera centre in the object frame
    d = dirs @ R                       # R^T d for each row
    return o, d


def _normals_to_cam(T_cam_obj: np.ndarray, n_local: np.ndarray) -> np.ndarray:
    return n_local @ T_cam_obj[:3, :3].T


def intersect_box(dirs, T_cam_obj, half):
    """Entry hit of rays with a box.

    Parameters
    ----------
    dirs : (N, 3) ray directions in the camera frame (z component 1).
    T_cam_obj : (4, 4) pose of the box in the camera frame.
    half : (3,) half extents in metres.

    Returns
    -------
    t : (N,) depth of the hit, ``inf`` where the ray misses.
    face : (N,) int face index (see :data:`BOX_FACES`), -1 on a miss.
    normal : (N, 3) outward unit normal at the hit, camera frame.
    """
    o, d = _to_local(T_cam_obj, dirs)
    half = np.asarray(half, dtype=np.float64)
    n = len(d)
    # slab by slab, one axis (column) at a time: numpy's loops over rows of length 3 are
    # slow; the values are the same as the (N, 3) form's
    t_enter, t_exit = np.full(n, -np.inf), np.full(n, np.inf)
    axis = np.zeros(n, np.intp)
    for k in range(3):
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / d[:, k]
            t1 = (-half[k] - o[k]) * inv
            t2 = (half[k] - o[k]) * inv
        tmin = np.minimum(t1, t2)
        tmax = np.maximum(t1, t2)
        tmin[np.isnan(tmin)] = -np.inf
        tmax[np.isnan(tmax)] = np.inf
        later = tmin > t_enter if k else np.ones(n, bool)    # the first axis of the largest entry
        axis[later] = k
        t_enter = np.maximum(t_enter, tmin)
        t_exit = np.minimum(t_exit, tmax)
    hit = (t_enter <= t_exit) & (t_enter > 0)
    idx = np.arange(n)
    sign = -np.sign(d[idx, axis])      # the entry face faces the camera
    face = np.where(hit, 2 * axis + (sign < 0), -1)
    n_local = np.zeros_like(d)
    n_local[idx, axis] = sign
    return np.where(hit, t_enter, np.inf), face, _normals_to_cam(T_cam_obj, n_local)


def intersect_cylinder(dirs, T_cam_obj, radius, half_length):
    """Entry hit of rays with a closed cylinder (axis = local z). Returns like :func:`intersect_box`."""
    o, d = _to_local(T_cam_obj, dirs)
    n = len(d)
    # Side: (ox + t dx)^2 + (oy + t dy)^2 = r^2
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = 2 * (o[0] * d[:, 0] + o[1] * d[:, 1])
    c = o[0] ** 2 + o[1] ** 2 - radius**2
    disc = b * b - 4 * a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        t_side = (-b - np.sqrt(disc)) / (2 * a)
    z_side = o[2] + t_side * d[:, 2]
    ok_side = (disc >= 0) & (a > 1e-15) & (t_side > 0) & (np.abs(z_side) <= half_length)
    t_side = np.where(ok_side, t_side, np.inf)
    # Caps: the cap facing the camera.
    with np.errstate(invalid="ignore", divide="ignore"):
        t_top = (half_length - o[2]) / d[:, 2]
        t_bot = (-half_length - o[2]) / d[:, 2]
    best_t, best_face = t_side, np.where(ok_side, 0, -1)
    for face, t_cap in ((1, t_top), (2, t_bot)):
        x = o[0] + t_cap * d[:, 0]
        y = o[1] + t_cap * d[:, 1]
        ok = (t_cap > 0) & (x * x + y * y <= radius**2)
        t_cap = np.where(ok, t_cap, np.inf)
        better = t_cap < best_t
        best_t = np.where(better, t_cap, best_t)
        best_face = np.where(better, face, best_face)
    p = o + best_t[:, None] * d
    n_local = np.zeros((n, 3))
    side = best_face == 0
    n_local[side, :2] = p[side, :2] / radius
    n_local[best_face == 1, 2] = 1.0
    n_local[best_face == 2, 2] = -1.0
    return best_t, best_face, _normals_to_cam(T_cam_obj, n_local)


def intersect_sphere(dirs, T_cam_obj, radius):
    """Entry hit of rays with a sphere. Returns like :func:`intersect_box` (face 0 on a hit)."""
    o, d = _to_local(T_cam_obj, dirs)
    a = np.einsum("ij,ij->i", d, d)
    b = 2 * d @ o
    c = o @ o - radius**2
    disc = b * b - 4 * a * c
    with np.errstate(invalid="ignore"):
        t = (-b - np.sqrt(disc)) / (2 * a)
    hit = (disc >= 0) & (t > 0)
    t = np.where(hit, t, np.inf)
    p = o + np.where(hit, t, 0)[:, None] * d
    n_local = p / radius
    return t, np.where(hit, 0, -1), _normals_to_cam(T_cam_obj, n_local)


def intersect_plane(dirs, plane):
    """Hit of rays with the plane ``n . p + c = 0`` (camera frame); ``inf`` where behind or parallel."""
    n, c = np.asarray(plane[:3], dtype=np.float64), float(plane[3])
    denom = dirs @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -c / denom
    return np.where((t > 0) & np.isfinite(t), t, np.inf)
