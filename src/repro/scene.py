"""Simulated Kinect V2 desk scenes: sampling, pybullet rendering and exact ground truth.

A scene is a desk (the world plane ``z = 0``) with ``K`` objects, each a hexahedron,
cylinder or sphere whose size lies in the paper's range (Sec. 4.1: 10 x 5 x 10 to
25 x 17 x 31 cm, width x height x depth), seen by one Kinect V2 from above the desk.
Sampling guarantees what the paper's data had: every object inside the field of view,
no two objects touching, none occluding another.

Rendering: an exact z-buffer. Each pixel's ray is intersected with the desk plane and
with the true shape of every object whose projected bounding box covers it, which gives
depth, visibility, face, surface primitive and normal of every pixel; the colour image is
shaded from the same hits (object colour or desk colour times the cosine of incidence,
white where the ray meets nothing). :mod:`repro.camera` then adds the sensor's noise.
pybullet's CPU renderer (TinyRenderer, :class:`Renderer`) is not in that path: it
tessellates curved shapes (its spheres lose about 8 % of their silhouette) and cost a
fifth of a scan's time for the colour alone; a test keeps it as an independent check that
rasterizer and exact z-buffer agree on more than 95 % of the object pixels.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math

import numpy as np
from scipy.spatial.transform import Rotation

from . import raycast
from .camera import KINECT_V2, Intrinsics, KinectV2Noise, apply_kinect_noise, look_at, pixel_rays
from .io import quiet_c_output
from .paper import SIZE_RANGE_M
from .primitives import NONE, ObjectPrimitive, SurfacePrimitive

SURFACES_PER_OBJECT = 8
"""Surface ids are ``SURFACES_PER_OBJECT * object_id + face`` (a box has 6 faces)."""


class SceneError(ValueError):
    """A scene cannot be built as asked (impossible parameters, objects that do not fit)."""


@dataclasses.dataclass(frozen=True)
class SceneConfig:
    """How scenes are drawn. Defaults follow the paper (Sec. 4.1) where it says anything.

    Attributes
    ----------
    n_objects : int
        Objects per scene (paper: 10).
    size_min, size_max : tuple of float
        Range of width x height x depth in metres (paper: 10x5x10 to 25x17x31 cm).
        For a box these are its edges along x, z and y; a standing cylinder's diameter
        is its width and depth, its length its height; a lying cylinder's diameter is
        its height and depth; a sphere's diameter satisfies all three ranges.
    distance : tuple of float
        Range of camera distance to the desk centre in metres (our choice).
    elevation_deg : tuple of float
        Range of the angle between viewing direction and desk, degrees (our choice).
    cylinder_lying : float
        Probability that a cylinder lies on its side rather than stands.
    min_gap : float
        Smallest gap between two objects' footprints on the desk, metres (no contact).
    image_margin_px : int
        Objects keep this far from the image border and from each other's silhouettes.
    desk_half_size : float
        The desk is a square of this half size around the world origin, metres.
    intrinsics : Intrinsics
        Sensor (Kinect V2 by default).
    noise : KinectV2Noise or KinectV1Noise
        Sensor noise (``KinectV2Noise(enabled=False)`` for exact geometry); with
        :data:`~repro.camera.KINECT_V1` intrinsics and :class:`~repro.camera.KinectV1Noise`
        the scans are those of a first-generation Kinect (:data:`SENSORS`).
    attempts : int
        Placement tries per object before the scene is started again.
    restarts : int
        Scene restarts before :class:`SceneError` is raised (bounds the run time).
    """

    n_objects: int = 10
    size_min: tuple = SIZE_RANGE_M[0]
    size_max: tuple = SIZE_RANGE_M[1]
    distance: tuple = (0.8, 1.5)
    elevation_deg: tuple = (30.0, 60.0)
    cylinder_lying: float = 0.5
    min_gap: float = 0.02
    image_margin_px: int = 6
    desk_half_size: float = 1.5
    intrinsics: Intrinsics = KINECT_V2
    noise: KinectV2Noise = KinectV2Noise()
    attempts: int = 300
    restarts: int = 30

    def __post_init__(self) -> None:
        validate_config(self)


SENSORS = ("kinect2", "kinect1")
"""Sensors a scan can be taken with (:func:`with_sensor`)."""


def with_sensor(cfg: SceneConfig, sensor: str) -> SceneConfig:
    """``cfg`` taken with ``sensor``: ``"kinect2"`` (the default, Kinect V2 at 512 x 424) or ``"kinect1"``
    (the first Kinect at 640 x 480, :class:`~repro.camera.KinectV1Noise`, as in the mOSD recordings).

    Examples
    --------
    >>> with_sensor(SceneConfig(), "kinect1").intrinsics.width
    640
    """
    from .camera import KINECT_V1, KinectV1Noise

    if sensor not in SENSORS:
        raise SceneError(f"sensor must be one of {list(SENSORS)}, got {sensor!r}")
    if sensor == "kinect2":
        return cfg
    return dataclasses.replace(cfg, intrinsics=KINECT_V1, noise=KinectV1Noise(enabled=cfg.noise.enabled))


def validate_config(cfg: SceneConfig) -> None:
    """Raise :class:`SceneError` naming the first impossible parameter."""
    if isinstance(cfg.n_objects, bool) or not isinstance(cfg.n_objects, (int, np.integer)):
        raise SceneError(f"n_objects must be an integer, got {cfg.n_objects!r}")
    if cfg.n_objects < 0:
        raise SceneError(f"n_objects must be >= 0, got {cfg.n_objects}")
    lo, hi = np.asarray(cfg.size_min, float), np.asarray(cfg.size_max, float)
    if lo.shape != (3,) or hi.shape != (3,):
        raise SceneError("size_min and size_max need three values: width, height, depth")
    if not np.all(lo > 0) or not np.all(hi >= lo):
        raise SceneError(f"need 0 < size_min <= size_max, got {tuple(lo)} and {tuple(hi)}")
    if lo.max() > hi.min():
        raise SceneError(
            f"size range {tuple(lo)}..{tuple(hi)} leaves no diameter that fits width, height and "
            "depth at once, so no sphere can be drawn")
    if max(lo[0], lo[1], lo[2]) > min(hi[1], hi[2]) or lo[0] > hi[0]:
        raise SceneError("size range leaves no lying-cylinder diameter")
    for name, (a, b), lim in (("distance", cfg.distance, (0.3, 10.0)),
                              ("elevation_deg", cfg.elevation_deg, (5.0, 90.0))):
        if not (lim[0] <= a <= b <= lim[1]):
            raise SceneError(f"{name} range must satisfy {lim[0]} <= low <= high <= {lim[1]}, got ({a}, {b})")
    if not 0 <= cfg.cylinder_lying <= 1:
        raise SceneError(f"cylinder_lying is a probability, got {cfg.cylinder_lying}")
    if cfg.min_gap < 0 or cfg.image_margin_px < 0 or cfg.attempts < 1 or cfg.restarts < 1:
        raise SceneError("min_gap, image_margin_px must be >= 0 and attempts, restarts >= 1")


@dataclasses.dataclass(frozen=True, eq=False)
class ObjectSpec:
    """One object: primitive, extents along its local axes and pose on the desk.

    ``extents`` are full lengths along the local x, y, z axes (metres): a box's edges; a
    cylinder's ``(diameter, diameter, length)`` with its axis along local z; a sphere's
    ``(diameter,) * 3``. ``T_world_object`` puts the shape's centre and axes in the world.
    """

    primitive: ObjectPrimitive
    extents: np.ndarray
    T_world_object: np.ndarray

    def to_dict(self) -> dict:
        """JSON-friendly form."""
        return {"primitive": ObjectPrimitive(self.primitive).label,
                "extents": [float(x) for x in self.extents],
                "T_world_object": np.asarray(self.T_world_object).tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> "ObjectSpec":
        """Inverse of :meth:`to_dict`."""
        return cls(ObjectPrimitive[d["primitive"].upper()], np.asarray(d["extents"], float),
                   np.asarray(d["T_world_object"], float))

    def corners_world(self) -> np.ndarray:
        """The 8 corners of the object's bounding box in the world frame."""
        s = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
        local = s * (np.asarray(self.extents) / 2)
        return local @ self.T_world_object[:3, :3].T + self.T_world_object[:3, 3]


@dataclasses.dataclass(frozen=True, eq=False)
class SceneSpec:
    """A sampled scene: the camera pose and the objects."""

    T_world_camera: np.ndarray
    objects: tuple


def resting_height(primitive, extents, R) -> float:
    """Height of the centre of a shape turned by ``R`` when its lowest point touches the desk."""
    e = np.asarray(extents, float)
    prim = ObjectPrimitive(primitive)
    if prim == ObjectPrimitive.SPHERE:
        return float(e[0] / 2)
    if prim == ObjectPrimitive.CYLINDER:
        az = abs(float(R[2, 2]))                  # vertical part of the axis
        return float(e[0] / 2 * math.sqrt(max(0.0, 1 - az * az)) + e[2] / 2 * az)
    return float(0.5 * np.abs(R[2]) @ e)


def single_object(primitive, extents, rotation=None, eye=(0.45, -0.35, 0.75), target=(0.0, 0.0, 0.05)) -> SceneSpec:
    """A scene of one object resting at the desk centre, seen from ``eye`` (world frame, metres).

    ``rotation`` (3 x 3) turns the object about its centre before it is put on the desk
    (e.g. 90 degrees about y lays a cylinder down). Used for the book's hand-checkable
    cases (Figure 5) and the tests.

    Examples
    --------
    >>> spec = single_object(ObjectPrimitive.SPHERE, (0.14, 0.14, 0.14))
    >>> round(float(spec.objects[0].T_world_object[2, 3]), 3)
    0.07
    """
    extents = np.asarray(extents, float)
    R = np.eye(3) if rotation is None else np.asarray(rotation, float)
    T = _pose(R, [0.0, 0.0, resting_height(primitive, extents, R)])
    return SceneSpec(look_at(eye, target), (ObjectSpec(ObjectPrimitive(primitive), extents, T),))


def _pose(R: np.ndarray, t) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T


def sample_camera(rng: np.random.Generator, cfg: SceneConfig = SceneConfig()) -> np.ndarray:
    """Draw ``T_world_camera``: distance, elevation and azimuth around the desk centre."""
    d = rng.uniform(*cfg.distance)
    el = math.radians(rng.uniform(*cfg.elevation_deg))
    az = rng.uniform(0, 2 * math.pi)
    eye = d * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    return look_at(eye, (0.0, 0.0, 0.0))


def sample_shape(rng: np.random.Generator, primitive: ObjectPrimitive, cfg: SceneConfig = SceneConfig()):
    """Draw extents and a resting orientation (rotation matrix) for one primitive."""
    lo, hi = np.asarray(cfg.size_min, float), np.asarray(cfg.size_max, float)
    a = rng.uniform(0, 2 * math.pi)
    yaw = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
    primitive = ObjectPrimitive(primitive)
    if primitive == ObjectPrimitive.HEXAHEDRON:
        w, h, d = rng.uniform(lo, hi)
        return np.array([w, d, h]), yaw
    if primitive == ObjectPrimitive.SPHERE:
        dia = rng.uniform(lo.max(), hi.min())
        return np.full(3, dia), yaw
    if rng.random() < cfg.cylinder_lying:          # axis horizontal, length = width
        dia = rng.uniform(max(lo[1], lo[2]), min(hi[1], hi[2]))
        length = rng.uniform(lo[0], hi[0])
        lie = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])   # 90 degrees about y
        return np.array([dia, dia, length]), yaw @ lie
    dia = rng.uniform(max(lo[0], lo[2]), min(hi[0], hi[2]))
    return np.array([dia, dia, rng.uniform(lo[1], hi[1])]), yaw


def convex_hull_2d(pts: np.ndarray) -> np.ndarray:
    """Convex hull of a few 2-D points, counter-clockwise (Andrew's monotone chain)."""
    p = sorted(map(tuple, np.asarray(pts, float)))

    def half(seq):
        out = []
        for q in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (q[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (q[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(q)
        return out

    lower, upper = half(p), half(reversed(p))
    return np.array(lower[:-1] + upper[:-1])


def _footprint(spec: ObjectSpec) -> np.ndarray:
    """The object's bounding rectangle on the desk (convex polygon, world xy)."""
    return convex_hull_2d(spec.corners_world()[:, :2])


def _outline(poly: np.ndarray) -> tuple:
    """A convex polygon with what :func:`_separated` needs of it: ``(vertices, centre, radius, edge normals)``."""
    c = poly.mean(0)
    edges = np.roll(poly, -1, axis=0) - poly
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True) + 1e-12
    return poly, c, np.sqrt(((poly - c) ** 2).sum(1).max()), normals


def _separated(a: tuple, b: tuple, gap: float) -> bool:
    """Separating-axis test of two convex polygons (:func:`_outline`): True when at least ``gap`` apart."""
    (pa_, ca, ra, na), (pb_, cb, rb, nb) = a, b
    if np.sqrt(((ca - cb) ** 2).sum()) >= ra + rb + gap:   # bounding circles apart: done
        return True
    for normals in (na, nb):
        pa, pb = pa_ @ normals.T, pb_ @ normals.T
        if np.any((pa.min(0) - pb.max(0) >= gap) | (pb.min(0) - pa.max(0) >= gap)):
            return True
    return False


def _silhouette(spec: ObjectSpec, T_cam_world: np.ndarray, intr: Intrinsics):
    """Convex hull of the projected bounding box (a superset of the silhouette), or None if behind."""
    c = spec.corners_world() @ T_cam_world[:3, :3].T + T_cam_world[:3, 3]
    if np.any(c[:, 2] < 0.1):
        return None
    uv = np.stack([intr.fx * c[:, 0] / c[:, 2] + intr.cx, intr.fy * c[:, 1] / c[:, 2] + intr.cy], axis=1)
    return convex_hull_2d(uv)


def try_place(rng: np.random.Generator, T_wc: np.ndarray, cfg: SceneConfig, shape, feet, sils):
    """One placement attempt: a desk point under a random pixel, then ``shape`` there.

    ``shape(rng, xy)`` draws the object for desk position ``xy`` and returns its
    :class:`ObjectSpec`, or None when it does not fit the desk. The object is accepted
    when its projected bounding box lies ``image_margin_px`` inside the image and keeps
    that far from every silhouette in ``sils``, and its footprint keeps ``min_gap`` from
    every footprint in ``feet`` (both lists of :func:`_outline` tuples).

    Returns
    -------
    tuple or None
        ``(spec, footprint, silhouette)`` of an accepted object (outlines), None otherwise.
    """
    intr, m = cfg.intrinsics, cfg.image_margin_px
    u, v = rng.uniform([m, m], [intr.width - 1 - m, intr.height - 1 - m])
    ray = T_wc[:3, :3] @ np.array([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, 1.0])
    if ray[2] >= -1e-6:
        return None
    xy = (T_wc[:3, 3] + ray * (-T_wc[2, 3] / ray[2]))[:2]
    spec = shape(rng, xy)
    if spec is None:
        return None
    sil = _silhouette(spec, np.linalg.inv(T_wc), intr)
    if sil is None or sil[:, 0].min() < m or sil[:, 1].min() < m \
            or sil[:, 0].max() > intr.width - 1 - m or sil[:, 1].max() > intr.height - 1 - m:
        return None
    foot, sil = _outline(_footprint(spec)), _outline(sil)
    if all(_separated(foot, f, cfg.min_gap) for f in feet) and all(_separated(sil, s, m) for s in sils):
        return spec, foot, sil
    return None


def place_objects(rng: np.random.Generator, cfg: SceneConfig, shapes):
    """Camera and one object per entry of ``shapes`` (see :func:`try_place`), by rejection.

    ``shapes`` is called as ``shapes(rng)`` at every scene restart and returns the list
    of ``shape`` functions, one per object. Attempts per object and restarts are bounded
    by ``cfg.attempts`` and ``cfg.restarts``.

    Raises
    ------
    SceneError
        The objects could not be placed.
    """
    n = 0
    for _ in range(cfg.restarts):
        T_wc = sample_camera(rng, cfg)
        placed, feet, sils = [], [], []
        todo = shapes(rng)
        n = len(todo)
        for shape in todo:
            for _ in range(cfg.attempts):
                hit = try_place(rng, T_wc, cfg, shape, feet, sils)
                if hit is not None:
                    placed.append(hit[0])
                    feet.append(hit[1])
                    sils.append(hit[2])
                    break
            else:
                break                       # this object did not fit: start the scene again
        else:
            return SceneSpec(T_wc, tuple(placed))
    raise SceneError(
        f"could not place {n} objects without contact or occlusion inside the field of view "
        f"after {cfg.restarts} scenes x {cfg.attempts} tries per object; ask for fewer objects, "
        "smaller sizes or a larger camera distance")


def sample_scene(rng: np.random.Generator, cfg: SceneConfig = SceneConfig()) -> SceneSpec:
    """Draw a camera and ``cfg.n_objects`` objects that fit the paper's conditions.

    Objects are placed by rejection (:func:`place_objects`): a position under a random
    pixel of the image, a random size and yaw; it is kept when its footprint is
    ``min_gap`` away from every other one (no contact), its projected bounding box lies
    inside the image (in view) and overlaps no other object's projected bounding box (no
    occlusion). The attempts are bounded, so an impossible request ends in
    :class:`SceneError`, not a hang.

    Examples
    --------
    >>> s = sample_scene(np.random.default_rng(0), SceneConfig(n_objects=3))
    >>> len(s.objects)
    3
    """
    validate_config(cfg)
    k = int(cfg.n_objects)

    def shape_of(prim):
        def shape(rng, xy):
            extents, R = sample_shape(rng, prim, cfg)
            if np.any(np.abs(xy) > cfg.desk_half_size - extents.max()):
                return None
            half_h = resting_height(prim, extents, R)    # rests on the desk
            return ObjectSpec(ObjectPrimitive(prim), extents, _pose(R, [xy[0], xy[1], half_h]))
        return shape

    def shapes(rng):
        prims = rng.permutation((np.arange(k) + rng.integers(3)) % 3)   # balanced; the extra ones rotate
        return [shape_of(p) for p in prims]

    return place_objects(rng, cfg, shapes)


# --------------------------------------------------------------------------- rendering

_DESK_RGBA = (0.72, 0.58, 0.42, 1.0)
_PALETTE = np.array([[0.85, 0.2, 0.2], [0.2, 0.6, 0.85], [0.3, 0.75, 0.3], [0.95, 0.75, 0.2],
                     [0.6, 0.35, 0.75], [0.95, 0.5, 0.15], [0.5, 0.5, 0.5], [0.2, 0.8, 0.75]])


def projection_matrix(intr: Intrinsics, near: float = 0.05, far: float = 10.0) -> list:
    """OpenGL projection matrix (column-major, as pybullet wants) matching ``intr`` exactly."""
    w, h = intr.width, intr.height
    P = np.zeros((4, 4))
    P[0, 0] = 2 * intr.fx / w
    P[0, 2] = 1 - 2 * intr.cx / w
    P[1, 1] = 2 * intr.fy / h
    P[1, 2] = 2 * (intr.cy + 1.0) / h - 1
    P[2, 2] = -(far + near) / (far - near)
    P[2, 3] = -2 * far * near / (far - near)
    P[3, 2] = -1
    return P.T.ravel().tolist()


def view_matrix(T_world_camera: np.ndarray) -> list:
    """OpenGL view matrix (column-major) of an OpenCV-convention camera pose."""
    gl = np.asarray(T_world_camera, float) @ np.diag([1.0, -1.0, -1.0, 1.0])
    return np.linalg.inv(gl).T.ravel().tolist()


class Renderer:
    """pybullet's CPU renderer with its own physics client (never the implicit default one).

    Not used to make scans (:func:`render_scan` shades its colour image from the exact
    hits); kept as an independent rasterizer that the tests hold the exact z-buffer
    against.

    Examples
    --------
    >>> with Renderer() as r:
    ...     spec = sample_scene(np.random.default_rng(1), SceneConfig(n_objects=2))
    ...     rgb, seg = r.render(spec, KINECT_V2)
    >>> rgb.shape, seg.shape
    ((424, 512, 3), (424, 512))
    """

    def __init__(self) -> None:
        with quiet_c_output():                     # pybullet prints its build date and argv[0]
            import pybullet
            from pybullet_utils import bullet_client

            self._p = pybullet
            self.client = bullet_client.BulletClient(connection_mode=pybullet.DIRECT)

    def close(self) -> None:
        """Disconnect the physics client."""
        if self.client is not None:
            self.client.disconnect()
            self.client = None

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def render(self, spec: SceneSpec, intr: Intrinsics):
        """Rasterize the objects of ``spec``: colour ``(H, W, 3) uint8`` and segmentation ``(H, W) int``.

        The segmentation holds the object index (position in ``spec.objects``) and ``-1``
        elsewhere. The desk is not rasterized (a screen-filling plane costs TinyRenderer
        four times the objects' time): :func:`render_scan` intersects it exactly.
        """
        c, p = self.client, self._p
        c.resetSimulation()
        body_to_index = {}
        for i, o in enumerate(spec.objects):
            rgba = list(_PALETTE[i % len(_PALETTE)]) + [1.0]
            e = np.asarray(o.extents)
            if o.primitive == ObjectPrimitive.HEXAHEDRON:
                vs = c.createVisualShape(p.GEOM_BOX, halfExtents=(e / 2).tolist(), rgbaColor=rgba)
            elif o.primitive == ObjectPrimitive.CYLINDER:
                vs = c.createVisualShape(p.GEOM_CYLINDER, radius=e[0] / 2, length=e[2], rgbaColor=rgba)
            else:
                vs = c.createVisualShape(p.GEOM_SPHERE, radius=e[0] / 2, rgbaColor=rgba)
            quat = Rotation.from_matrix(o.T_world_object[:3, :3]).as_quat()  # x, y, z, w like pybullet
            body = c.createMultiBody(0, -1, vs, basePosition=o.T_world_object[:3, 3].tolist(),
                                     baseOrientation=quat.tolist())
            body_to_index[body] = i
        _, _, rgba, _, seg = c.getCameraImage(
            intr.width, intr.height, view_matrix(spec.T_world_camera), projection_matrix(intr),
            renderer=p.ER_TINY_RENDERER)
        rgb = np.asarray(rgba, np.uint8).reshape(intr.height, intr.width, 4)[..., :3]
        seg = np.asarray(seg).reshape(intr.height, intr.width)
        lut = np.full(max(body_to_index, default=0) + 2, -1, dtype=np.int32)
        for b, i in body_to_index.items():
            lut[b] = i
        out = np.where(seg >= 0, lut[np.clip(seg, 0, len(lut) - 1)], -1)
        return rgb, out


def desk_plane_camera(T_world_camera: np.ndarray) -> np.ndarray:
    """The desk plane ``z_world = 0`` as ``(n, c)`` with ``n . p + c = 0`` in the camera frame."""
    R, t = T_world_camera[:3, :3], T_world_camera[:3, 3]
    n = R.T @ np.array([0.0, 0.0, 1.0])
    return np.append(n, t[2])   # a camera-frame point p is at world height n . p + t_z


_SURFACE_LUT = np.full((4, 6), NONE, np.int8)
"""Surface primitive of face ``f`` of object primitive ``p`` at ``[p, f]`` (row 3: none)."""
_SURFACE_LUT[ObjectPrimitive.HEXAHEDRON, :] = SurfacePrimitive.RECTANGLE
_SURFACE_LUT[ObjectPrimitive.CYLINDER, 0] = SurfacePrimitive.CYLINDRICAL_SURFACE
_SURFACE_LUT[ObjectPrimitive.CYLINDER, 1:3] = SurfacePrimitive.DISK
_SURFACE_LUT[ObjectPrimitive.SPHERE, 0] = SurfacePrimitive.SPHERICAL_CAP


def desk_depth(T_world_camera: np.ndarray, intr: Intrinsics, desk_half_size: float):
    """The exact desk z-buffer every renderer starts from, pixel by pixel (flattened).

    Returns
    -------
    rays, ray_norm : numpy.ndarray
        Pixel rays (z = 1) and their lengths (:func:`_rays`).
    plane : numpy.ndarray
        The desk plane in the camera frame (:func:`desk_plane_camera`).
    depth : numpy.ndarray
        Depth of the desk plane where the ray meets the desk square of half side
        ``desk_half_size`` in front of the camera, inf elsewhere.
    cos_theta : numpy.ndarray
        Cosine of the incidence angle on the desk (0 off the desk).
    on_desk : numpy.ndarray
        Which rays meet the desk.
    """
    rays, ray_norm = _rays(intr)
    plane = desk_plane_camera(T_world_camera)
    along = rays @ plane[:3]
    with np.errstate(divide="ignore"):
        t_desk = -plane[3] / along
    # x and y one column at a time: numpy's (N, 2) broadcasts and axis-1 reductions run a
    # slow loop of length 2 (5 ms each at 512x424); the values are the same
    xy = rays @ T_world_camera[:2, :3].T
    on_desk = t_desk > 0
    for k in (0, 1):
        on_desk &= np.abs(xy[:, k] * t_desk + T_world_camera[k, 3]) <= desk_half_size
    return (rays, ray_norm, plane, np.where(on_desk, t_desk, np.inf), np.where(on_desk, -along / ray_norm, 0.0),
            on_desk)


@functools.lru_cache(maxsize=4)
def _rays(intr: Intrinsics):
    rays = pixel_rays(intr).reshape(-1, 3)
    rays.flags.writeable = False
    norm = np.linalg.norm(rays, axis=1)
    norm.flags.writeable = False
    return rays, norm


def exact_intersection(spec: ObjectSpec, T_cam_world: np.ndarray, dirs: np.ndarray):
    """Exact hit of camera rays ``dirs`` with one object: ``(depth, face, normal)``."""
    T = T_cam_world @ spec.T_world_object
    e = np.asarray(spec.extents)
    if spec.primitive == ObjectPrimitive.HEXAHEDRON:
        return raycast.intersect_box(dirs, T, e / 2)
    if spec.primitive == ObjectPrimitive.CYLINDER:
        return raycast.intersect_cylinder(dirs, T, e[0] / 2, e[2] / 2)
    return raycast.intersect_sphere(dirs, T, e[0] / 2)


def shade(owner: np.ndarray, cos_theta: np.ndarray, on_desk: np.ndarray) -> np.ndarray:
    """Colour of each pixel from its exact hit: ``(N, 3) uint8``.

    Object ``i`` (``owner == i``) in palette colour ``i``, the desk in its colour, both
    times ``0.55 + 0.45 cos(incidence)`` (the cosine in 64 steps, looked up in a table);
    white where the ray meets nothing.
    """
    n = len(_PALETTE)
    colour = np.where(owner >= 0, owner % n, np.where(on_desk, n, n + 1))
    level = np.rint(63 * np.clip(cos_theta, 0.0, 1.0)).astype(np.intp)
    level[colour == n + 1] = 64                  # unlit white
    return np.take(_SHADE_LUT.reshape(-1, 3), colour * 65 + level, axis=0)


_SHADE_LUT = np.concatenate([
    (255 * np.vstack([_PALETTE, _DESK_RGBA[:3], [1.0, 1.0, 1.0]])[:, None, :]
     * (0.55 + 0.45 * np.linspace(0.0, 1.0, 64))[None, :, None]).astype(np.uint8),
    np.full((len(_PALETTE) + 2, 1, 3), 255, np.uint8)], axis=1)
"""Shaded colours ``[colour, level]``: palette, desk, white; levels 0-63 of the cosine, 64 unlit."""


def render_scan(spec: SceneSpec, cfg: SceneConfig = SceneConfig(), rng: np.random.Generator | None = None):
    """Render ``spec`` into a :class:`~repro.io.Scan` with exact per-pixel ground truth.

    Parameters
    ----------
    spec : SceneSpec
        From :func:`sample_scene`.
    cfg : SceneConfig
        Sensor and noise settings.
    rng : numpy.random.Generator, optional
        Noise source (required when ``cfg.noise.enabled``).
    """
    from .io import Scan

    intr = cfg.intrinsics
    if cfg.noise.enabled and rng is None:
        raise ValueError("render_scan needs an rng when noise is enabled")
    T_cw = np.linalg.inv(spec.T_world_camera)
    h, w = intr.height, intr.width
    # Exact z-buffer: the desk plane everywhere, then each object inside its projected box.
    rays, ray_norm, plane, depth, cos_theta, on_desk = desk_depth(spec.T_world_camera, intr, cfg.desk_half_size)
    face = np.full(h * w, -1, np.int32)
    owner = np.full(h * w, -1, np.int32)
    for i, o in enumerate(spec.objects):
        sil = _silhouette(o, T_cw, intr)
        if sil is None:
            continue
        u0, v0 = np.maximum(np.floor(sil.min(0)).astype(int) - 1, 0)
        u1, v1 = np.minimum(np.ceil(sil.max(0)).astype(int) + 1, [w - 1, h - 1])
        if u0 > u1 or v0 > v1:
            continue
        idx = (np.arange(v0, v1 + 1)[:, None] * w + np.arange(u0, u1 + 1)[None, :]).ravel()
        t, f, n = exact_intersection(o, T_cw, rays[idx])
        closer = t < depth[idx]
        idx, t, f, n = idx[closer], t[closer], f[closer], n[closer]
        depth[idx], face[idx], owner[idx] = t, f, i
        cos_theta[idx] = -np.einsum("ij,ij->i", rays[idx], n) / ray_norm[idx]
    rgb = shade(owner, cos_theta, on_desk).reshape(h, w, 3)
    depth[~np.isfinite(depth)] = np.nan
    theta = np.arccos(np.clip(cos_theta, 0.0, 1.0)).reshape(h, w)
    depth = depth.reshape(h, w)
    points, keep = apply_kinect_noise(depth, theta, intr, rng, cfg.noise)
    owner, face = owner.reshape(h, w), face.reshape(h, w)
    obj = np.where(keep & (owner >= 0), owner, NONE).astype(np.int32)
    surf = np.where(obj >= 0, SURFACES_PER_OBJECT * obj + face, NONE).astype(np.int32)
    # Lookup tables object index -> object primitive, (object primitive, face) -> surface primitive.
    prim_of = np.array([int(o.primitive) for o in spec.objects] + [NONE], np.int8)
    oprim = prim_of[obj]                       # obj == -1 picks the trailing NONE
    sprim = _SURFACE_LUT[oprim.astype(np.intp), np.maximum(face, 0)]
    sprim[obj < 0] = NONE
    meta = {"objects": [o.to_dict() for o in spec.objects], "desk_plane": plane.tolist(),
            "noise": dataclasses.asdict(cfg.noise)}
    return Scan(points=points, intrinsics=intr, T_world_camera=spec.T_world_camera,
                labels={"object_id": obj, "surface_id": surf, "surface_primitive": sprim,
                        "object_primitive": oprim}, rgb=rgb, meta=meta)


def simulate(seed: int, cfg: SceneConfig = SceneConfig()):
    """One scan from one seed: the same seed and configuration give a bit-identical scan.

    Examples
    --------
    >>> scan = simulate(0, SceneConfig(n_objects=3))
    >>> scan.points.shape, np.unique(scan.labels["object_id"]).tolist()
    ((424, 512, 3), [-1, 0, 1, 2])
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SceneError(f"seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng(int(seed))
    spec = sample_scene(rng, cfg)
    scan = render_scan(spec, cfg, rng)
    scan.meta["seed"] = int(seed)
    scan.meta["config"] = config_to_dict(cfg)
    return scan


def config_to_dict(cfg: SceneConfig) -> dict:
    """JSON-friendly form of a :class:`SceneConfig`."""
    d = dataclasses.asdict(cfg)
    d["intrinsics"] = cfg.intrinsics.to_dict()
    return json.loads(json.dumps(d))
