"""Pinhole intrinsics, back-projection and the depth-noise models of the Kinect V2 and the first Kinect.

Frames: the camera frame follows the OpenCV convention (x right, y down, z forward,
metres). A pixel ``(u, v)`` is column ``u``, row ``v``; its centre sits at integer
coordinates, so a symmetric image has ``cx = (width - 1) / 2``.
"""

from __future__ import annotations

import dataclasses
import math

import numba

import numpy as np


@dataclasses.dataclass(frozen=True)
class Intrinsics:
    """Pinhole camera intrinsics (pixels).

    Examples
    --------
    >>> k = Intrinsics.from_fov(512, 424, 70.6, 60.0)
    >>> round(k.fov_deg[0], 1), round(k.fov_deg[1], 1)
    (70.6, 60.0)
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"image size must be positive, got {self.width}x{self.height}")
        if not (self.fx > 0 and self.fy > 0):
            raise ValueError(f"focal lengths must be positive, got fx={self.fx}, fy={self.fy}")

    @classmethod
    def from_fov(cls, width: int, height: int, hfov_deg: float, vfov_deg: float) -> "Intrinsics":
        """Intrinsics of a centred pinhole with the given full fields of view (degrees)."""
        if not (0 < hfov_deg < 180 and 0 < vfov_deg < 180):
            raise ValueError(f"fields of view must lie in (0, 180) degrees, got {hfov_deg}, {vfov_deg}")
        fx = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
        fy = (height / 2.0) / math.tan(math.radians(vfov_deg) / 2.0)
        return cls(width, height, fx, fy, (width - 1) / 2.0, (height - 1) / 2.0)

    @property
    def fov_deg(self) -> tuple[float, float]:
        """Full horizontal and vertical field of view in degrees."""
        return (
            math.degrees(2 * math.atan((self.width / 2.0) / self.fx)),
            math.degrees(2 * math.atan((self.height / 2.0) / self.fy)),
        )

    @property
    def matrix(self) -> np.ndarray:
        """The 3x3 camera matrix K."""
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])

    def to_dict(self) -> dict:
        """Plain-dict form (JSON friendly)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "Intrinsics":
        """Inverse of :meth:`to_dict`."""
        return cls(int(d["width"]), int(d["height"]), float(d["fx"]), float(d["fy"]),
                   float(d["cx"]), float(d["cy"]))

    def to_array(self) -> np.ndarray:
        """``[fx, fy, cx, cy, width, height]`` as float64, the layout of scan files."""
        return np.array([self.fx, self.fy, self.cx, self.cy, self.width, self.height], dtype=np.float64)

    @classmethod
    def from_array(cls, a) -> "Intrinsics":
        """Inverse of :meth:`to_array`."""
        a = np.asarray(a, dtype=np.float64).ravel()
        if a.size != 6:
            raise ValueError(f"intrinsics array must hold fx, fy, cx, cy, width, height; got {a.size} values")
        return cls(int(a[4]), int(a[5]), float(a[0]), float(a[1]), float(a[2]), float(a[3]))


KINECT_V2 = Intrinsics.from_fov(512, 424, 70.6, 60.0)
"""Kinect V2 depth camera: 512x424 pixels, 70.6 x 60 degree field of view."""

KINECT_V1 = Intrinsics(width=640, height=480, fx=525.0, fy=525.0, cx=319.5, cy=239.5)
"""First-generation Kinect depth camera as the mOSD recordings store it (640 x 480, fx = fy = 525)."""

SR300 = Intrinsics.from_fov(640, 480, 68.0, 54.0)
"""Intel RealSense SR300 depth camera: 640x480 pixels, 68 x 54 degree field of view."""


def pixel_rays(intr: Intrinsics) -> np.ndarray:
    """Ray directions of every pixel, scaled so that their z component is 1.

    Returns
    -------
    numpy.ndarray
        ``(height, width, 3)`` float64; a point at depth ``z`` on pixel ``(u, v)`` is
        ``z * rays[v, u]``.
    """
    u = (np.arange(intr.width) - intr.cx) / intr.fx
    v = (np.arange(intr.height) - intr.cy) / intr.fy
    rays = np.empty((intr.height, intr.width, 3))
    rays[..., 0] = u[None, :]
    rays[..., 1] = v[:, None]
    rays[..., 2] = 1.0
    return rays


def depth_to_points(depth: np.ndarray, intr: Intrinsics) -> np.ndarray:
    """Back-project a depth image (metres, NaN or 0 = invalid) to organized points.

    Examples
    --------
    >>> k = Intrinsics.from_fov(4, 3, 90, 90)
    >>> depth_to_points(np.ones((3, 4)), k).shape
    (3, 4, 3)
    """
    depth = np.asarray(depth, dtype=np.float64)
    if depth.shape != (intr.height, intr.width):
        raise ValueError(f"depth image is {depth.shape}, intrinsics say {(intr.height, intr.width)}")
    d = np.where(depth > 0, depth, np.nan)
    return pixel_rays(intr) * d[..., None]


def project_points(points: np.ndarray, intr: Intrinsics) -> np.ndarray:
    """Project camera-frame points to pixel coordinates ``(u, v)`` (float)."""
    p = np.asarray(points, dtype=np.float64)
    z = p[..., 2]
    return np.stack([intr.fx * p[..., 0] / z + intr.cx, intr.fy * p[..., 1] / z + intr.cy], axis=-1)


def estimate_intrinsics(points: np.ndarray) -> Intrinsics:
    """Pinhole intrinsics of an organized cloud (H x W x 3, camera frame) from its own points.

    For foreign scans that come without intrinsics: ``u = fx x / z + cx`` and
    ``v = fy y / z + cy`` are fitted by least squares over the valid pixels.

    Raises
    ------
    ValueError
        Not organized, or fewer than 10 valid points.
    """
    p = np.asarray(points, np.float64)
    if p.ndim != 3 or p.shape[-1] != 3:
        raise ValueError(f"intrinsics can only be estimated from an organized (H, W, 3) cloud, got {p.shape}")
    v, u = np.mgrid[0:p.shape[0], 0:p.shape[1]]
    ok = np.all(np.isfinite(p), axis=-1) & (p[..., 2] > 0)
    if ok.sum() < 10:
        raise ValueError("too few valid points to estimate intrinsics")
    x, y = p[ok, 0] / p[ok, 2], p[ok, 1] / p[ok, 2]
    fx, cx = np.linalg.lstsq(np.c_[x, np.ones_like(x)], u[ok].astype(float), rcond=None)[0]
    fy, cy = np.linalg.lstsq(np.c_[y, np.ones_like(y)], v[ok].astype(float), rcond=None)[0]
    return Intrinsics(p.shape[1], p.shape[0], float(fx), float(fy), float(cx), float(cy))


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Camera-to-world transform ``T_world_camera`` of a camera at ``eye`` looking at ``target``.

    The camera's z axis points at the target, x to the right of the image, y down.
    """
    eye = np.asarray(eye, dtype=np.float64)
    z = np.asarray(target, dtype=np.float64) - eye
    n = np.linalg.norm(z)
    if n == 0:
        raise ValueError("eye and target coincide")
    z /= n
    x = np.cross(z, np.asarray(up, dtype=np.float64))
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("viewing direction is parallel to the up vector")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye
    return T


@dataclasses.dataclass(frozen=True)
class KinectV2Noise:
    """Kinect V2 depth noise after Fankhauser et al. (2015).

    Axial noise (standard deviation, millimetres, ``z`` in metres, ``theta`` the angle
    between the viewing ray and the surface normal)::

        sigma_z = 1.5 - 0.5 z + 0.3 z**2 + 0.1 z**1.5 theta**2 / (pi/2 - theta)**2

    Lateral noise is modelled as an isotropic shift of the measured point perpendicular
    to the ray, ``lateral_px`` pixels standard deviation (our choice; Fankhauser et al.
    found the lateral spread to be about one pixel and almost independent of distance).
    Dropouts: returns fail at grazing angles (probability rising linearly from 0 at
    ``grazing_start_deg`` to 1 at ``grazing_end_deg``) and next to depth edges
    (``edge_dropout`` probability for pixels with a 4-neighbour more than
    ``edge_jump`` metres away in depth). ``enabled=False`` switches all of it off;
    ``scale`` multiplies the axial and lateral spread (chapter 6 ablates it at 2).
    """

    enabled: bool = True
    scale: float = 1.0
    lateral_px: float = 0.5
    grazing_start_deg: float = 75.0
    grazing_end_deg: float = 87.0
    edge_jump: float = 0.02
    edge_dropout: float = 0.5
    min_range: float = 0.5
    max_range: float = 4.5

    def __post_init__(self) -> None:
        if self.lateral_px < 0 or not 0 <= self.edge_dropout <= 1:
            raise ValueError("lateral_px must be >= 0 and edge_dropout in [0, 1]")
        if not self.scale >= 0:
            raise ValueError(f"scale must be >= 0, got {self.scale}")
        if not 0 < self.grazing_start_deg < self.grazing_end_deg <= 90:
            raise ValueError("need 0 < grazing_start_deg < grazing_end_deg <= 90")


def axial_sigma(z, theta) -> np.ndarray:
    """Axial depth noise of the Kinect V2 (Fankhauser et al. 2015), in **metres**.

    Parameters
    ----------
    z : array_like
        Depth in metres.
    theta : array_like
        Incidence angle (ray vs. surface normal) in radians, in ``[0, pi/2)``.
    """
    z = np.asarray(z, dtype=np.float64)
    theta = np.clip(np.asarray(theta, dtype=np.float64), 0.0, math.pi / 2 - 1e-3)
    r = theta / (math.pi / 2 - theta)
    mm = 1.5 - 0.5 * z + 0.3 * z * z + 0.1 * z * np.sqrt(z) * r * r
    return mm * 1e-3


def depth_edges(depth: np.ndarray, jump: float) -> np.ndarray:
    """Pixels with a valid 4-neighbour whose depth differs by more than ``jump`` (or an invalid one)."""
    d = np.where(np.isfinite(depth), depth, np.inf).astype(np.float32)
    edge = np.zeros(depth.shape, dtype=bool)
    for a, b in ((np.s_[1:, :], np.s_[:-1, :]), (np.s_[:, 1:], np.s_[:, :-1])):
        with np.errstate(invalid="ignore"):
            diff = np.abs(d[a] - d[b])
        big = ~(diff <= jump)  # inf - inf is nan: a pair of invalid pixels is not an edge
        big &= np.isfinite(d[a]) | np.isfinite(d[b])
        edge[a] |= big
        edge[b] |= big
    return edge & np.isfinite(depth)


@dataclasses.dataclass(frozen=True)
class KinectV1Noise:
    """First-generation Kinect (structured light) depth noise.

    Axial noise after Nguyen, Izadi and Lovell (2012), standard deviation in metres
    (``z`` in metres, ``theta`` the incidence angle)::

        sigma_z = 0.0012 + 0.0019 (z - 0.4)**2 + 0.0001 / sqrt(z) * theta**2 / (pi/2 - theta)**2

    and lateral noise of ``0.8 + 0.035 theta / (pi/2 - theta)`` pixels (their fit). The
    sensor measures disparity, in 1/``subpixel`` pixel steps between a projector and a
    camera ``baseline_m`` apart at ``focal_px`` (Khoshelham and Elberink 2012): the noise
    is added to the disparity, which is then rounded, so the depth comes in steps that
    grow with z squared (2.9 mm at 1 m for the defaults); the result is stored in whole
    millimetres (``depth_step_m``), as the mOSD recordings store it. Dropouts: at grazing
    angles as for :class:`KinectV2Noise`, and within ``edge_width_px`` pixels of a depth
    edge with probability ``edge_dropout`` (the projector's pattern is lost where the
    surface jumps; the width was chosen against the mOSD learn split's missing pixels
    around objects, chapter 9). ``scale`` multiplies the axial and lateral spread.
    """

    enabled: bool = True
    scale: float = 1.0
    baseline_m: float = 0.075
    focal_px: float = 580.0
    subpixel: int = 8
    depth_step_m: float = 0.001
    grazing_start_deg: float = 70.0
    grazing_end_deg: float = 85.0
    edge_jump: float = 0.02
    edge_dropout: float = 0.5
    edge_width_px: int = 1
    min_range: float = 0.5
    max_range: float = 4.0
    model: str = "kinect1"

    def __post_init__(self) -> None:
        if not 0 <= self.edge_dropout <= 1 or self.edge_width_px < 0:
            raise ValueError("edge_dropout must lie in [0, 1] and edge_width_px be >= 0")
        if not self.scale >= 0 or not self.baseline_m > 0 or not self.focal_px > 0 or self.subpixel < 1:
            raise ValueError("scale >= 0, baseline_m > 0, focal_px > 0 and subpixel >= 1")
        if not 0 < self.grazing_start_deg < self.grazing_end_deg <= 90:
            raise ValueError("need 0 < grazing_start_deg < grazing_end_deg <= 90")


def kinect1_axial_sigma(z, theta) -> np.ndarray:
    """Axial depth noise of the first Kinect (Nguyen, Izadi and Lovell 2012), in metres."""
    z = np.asarray(z, dtype=np.float64)
    theta = np.clip(np.asarray(theta, dtype=np.float64), 0.0, math.pi / 2 - 1e-3)
    r = theta / (math.pi / 2 - theta)
    return 0.0012 + 0.0019 * (z - 0.4) ** 2 + 0.0001 / np.sqrt(z) * r * r


def disparity_steps(z, noise: KinectV1Noise = KinectV1Noise()) -> np.ndarray:
    """Depths ``z`` (metres) as the first Kinect returns them: rounded to whole disparity steps, then millimetres.

    Examples
    --------
    >>> z = np.array([1.0, 1.001, 1.002, 1.003, 1.004])
    >>> np.round(np.unique(disparity_steps(z)), 4).tolist()      # five depths, two of the sensor's levels
    [1.0, 1.003]
    """
    k = noise.focal_px * noise.baseline_m * noise.subpixel         # z * disparity (in 1/subpixel px)
    d = np.maximum(np.round(k / np.asarray(z, dtype=np.float64)), 1.0)
    zq = k / d
    return np.round(zq / noise.depth_step_m) * noise.depth_step_m if noise.depth_step_m > 0 else zq


def dilate(mask: np.ndarray, r: int) -> np.ndarray:
    """``mask`` grown by ``r`` pixels over the 4-neighbourhood (``r = 0``: a copy)."""
    from scipy import ndimage

    return ndimage.binary_dilation(mask, iterations=r) if r > 0 else np.array(mask, bool)


def _apply_kinect1_noise(depth, theta, intr, rng, noise: KinectV1Noise):
    valid = np.isfinite(depth) & (depth >= noise.min_range) & (depth <= noise.max_range)
    idx = np.flatnonzero(valid)
    th = theta.ravel()[idx]
    th = np.where(np.isfinite(th), th, math.pi / 2)
    span = math.radians(noise.grazing_end_deg - noise.grazing_start_deg)
    p_drop = np.clip((th - math.radians(noise.grazing_start_deg)) / span, 0, 1)
    near_edge = dilate(depth_edges(depth, noise.edge_jump), noise.edge_width_px).ravel()[idx]
    p_drop = np.where(near_edge, np.maximum(p_drop, noise.edge_dropout), p_drop)
    keep_v = rng.random(idx.size) >= p_drop
    idx, th = idx[keep_v], th[keep_v]
    z = np.asarray(depth.ravel()[idx], dtype=np.float64)
    g = rng.standard_normal((3, idx.size))
    k = noise.focal_px * noise.baseline_m * noise.subpixel
    sigma_d = noise.scale * kinect1_axial_sigma(z, th) * k / (z * z)     # the axial spread, in disparity steps
    z = disparity_steps(k / (k / z + g[0] * sigma_d), noise).astype(np.float32)
    lateral = noise.scale * (0.8 + 0.035 * th / (math.pi / 2 - np.minimum(th, math.pi / 2 - 1e-3)))
    v, u = np.divmod(idx, intr.width)
    pts = np.full((depth.size, 3), np.nan, dtype=np.float32)
    pts[idx, 0] = (u + g[1] * lateral - intr.cx) * (z / intr.fx)
    pts[idx, 1] = (v + g[2] * lateral - intr.cy) * (z / intr.fy)
    pts[idx, 2] = z
    keep = np.zeros(depth.shape, bool)
    keep.ravel()[idx] = True
    return pts.reshape(depth.shape + (3,)), keep


@numba.njit(cache=True)
def _v2_noisy_points(z, th, idx, g, scale, lateral, fx, fy, cx, cy, width, out):
    """The Kinect V2 model's noisy points, written into ``out`` (flattened ``(H W, 3)``) at ``idx``.

    Axial noise ``g[0]`` times ``scale`` :func:`axial_sigma` on the exact depths ``z`` at the
    incidence angles ``th``; then the point moves in the image plane by ``g[1:]`` times
    ``lateral`` pixels. One compiled pass instead of a dozen array passes; the arithmetic
    (and the float32 / float64 of each step) is numpy's, so the scans are bit for bit the same.
    """
    half_pi = math.pi / 2
    hi = math.pi / 2 - 1e-3
    lat = np.float32(lateral)
    fx32, fy32 = np.float32(fx), np.float32(fy)
    for k in range(idx.size):
        zk = z[k]
        t = min(max(th[k], 0.0), hi)
        r = t / (half_pi - t)
        mm = 1.5 - 0.5 * zk + 0.3 * zk * zk + 0.1 * zk * math.sqrt(zk) * r * r
        zn = np.float32(zk + np.float64(g[0, k]) * (scale * (mm * 1e-3)))
        i = idx[k]
        v = i // width
        u = i - v * width
        out[i, 0] = np.float32((np.float64(u) + np.float64(g[1, k] * lat) - cx) * np.float64(zn / fx32))
        out[i, 1] = np.float32((np.float64(v) + np.float64(g[2, k] * lat) - cy) * np.float64(zn / fy32))
        out[i, 2] = zn


def apply_kinect_noise(depth: np.ndarray, theta: np.ndarray, intr: Intrinsics,
                       rng: np.random.Generator, noise: KinectV2Noise = KinectV2Noise()):
    """Apply :class:`KinectV2Noise` (or :class:`KinectV1Noise`) to an exact depth image.

    Returns
    -------
    points : numpy.ndarray
        ``(H, W, 3)`` noisy camera-frame points, NaN where the return was dropped.
    keep : numpy.ndarray
        ``(H, W)`` bool, which pixels survived.
    """
    valid = np.isfinite(depth) & (depth >= noise.min_range) & (depth <= noise.max_range)
    if not noise.enabled:
        pts = depth_to_points(np.where(valid, depth, np.nan), intr)
        return pts, valid
    if isinstance(noise, KinectV1Noise):
        return _apply_kinect1_noise(depth, theta, intr, rng, noise)
    idx = np.flatnonzero(valid)                     # work only on pixels with a return
    th = theta.ravel()[idx]
    th = np.where(np.isfinite(th), th, math.pi / 2)
    span = math.radians(noise.grazing_end_deg - noise.grazing_start_deg)
    p_drop = np.clip((th - math.radians(noise.grazing_start_deg)) / span, 0, 1)
    at_edge = depth_edges(depth, noise.edge_jump).ravel()[idx]
    p_drop = np.where(at_edge, np.maximum(p_drop, noise.edge_dropout), p_drop)
    keep_v = rng.random(idx.size) >= p_drop
    idx, th = idx[keep_v], th[keep_v]
    z = np.asarray(depth.ravel()[idx], dtype=np.float64)
    g = rng.standard_normal((3, idx.size), dtype=np.float32)   # axial, lateral u, lateral v
    pts = np.full((depth.size, 3), np.nan, dtype=np.float32)
    _v2_noisy_points(z, np.asarray(th, dtype=np.float64), idx, g, float(noise.scale), float(noise.scale * noise.lateral_px),
                     float(intr.fx), float(intr.fy), float(intr.cx), float(intr.cy), int(intr.width), pts)
    pts = pts.reshape(depth.shape + (3,))
    keep = np.zeros(depth.shape, bool)
    keep.ravel()[idx] = True
    return pts, keep
