"""Everyday objects: desk scans of scanned YCB meshes, for testing only.

The simulated scenes of :mod:`repro.scene` hold exact primitives. Real objects are not
exact: boxes have bevelled edges, bulging faces and printed seams, cans have rims and
lids. This module renders desk scenes of four meshes of real objects from the YCB
object set (Calli et al. 2015; the files and their licence are in ``data/ycb/``) with
the same camera, desk and Kinect V2 noise as the training scenes, and labels every
pixel from the mesh triangle its ray hits. Nothing here is ever used to train or tune:
the chapter that uses it reports how the method and its baselines do on shapes they
have never seen.

Ground truth
------------
Each mesh is first put in its own frame (:func:`load_mesh`): centred on its bounding
box, turned about the vertical so that its flat faces look along the axes. A triangle
then gets a surface primitive from its normal, within ``label_angle`` degrees:

* box-like objects (cracker box, foam brick, potted-meat can): a normal along one of
  the six axis directions marks that face, a rectangle;
* the soup can: a normal along its axis marks the top or bottom, a disk; a normal
  perpendicular to it marks the side, a cylindrical surface.

Triangles in between (rounded edges, rims, bevels) get no surface primitive; their
pixels still belong to the object, and a segment made mostly of them is left out of the
surface score, as segments without ground truth are in :mod:`repro.experiment`.

Rays are cast with Open3D's ``RaycastingScene`` (Embree); the desk is the exact plane,
as in :func:`repro.scene.render_scan`.

Grasping
--------
:func:`repro.sim.trial.run_mesh_trial` puts one mesh (:data:`GRASP_OBJECTS`, the
mustard bottle among them) on chapter 7's desk: pybullet collides its convex
decomposition (``collision_vhacd.obj``, placed with :attr:`Mesh.file_rotation` and
:attr:`Mesh.file_offset`), and the scan is cast against the visual mesh.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from . import paths
from .camera import apply_kinect_noise
from .data.seeds import EVERYDAY_TEST
from .io import Scan, open3d, read_mesh
from .primitives import NONE, ObjectPrimitive, SurfacePrimitive
from .scene import (SURFACES_PER_OBJECT, ObjectSpec, SceneConfig, SceneError, SceneSpec, _pose, desk_depth,
                    place_objects)

YCB_OBJECTS = {
    "YcbCrackerBox": ObjectPrimitive.HEXAHEDRON,
    "YcbFoamBrick": ObjectPrimitive.HEXAHEDRON,
    "YcbPottedMeatCan": ObjectPrimitive.HEXAHEDRON,
    "YcbTomatoSoupCan": ObjectPrimitive.CYLINDER,
    "YcbChipsCan": ObjectPrimitive.CYLINDER,
}
"""The meshes the scenes are drawn from and the object primitive each one is scored against.

(The meshes that no primitive fits exactly, the mustard bottle, the banana, the power drill
and the strawberry, are not among them; the set has no ball, so these scenes hold no
spheres.)"""

GRASP_OBJECTS = {name: YCB_OBJECTS.get(name) for name in (
    "YcbCrackerBox", "YcbFoamBrick", "YcbPottedMeatCan", "YcbTomatoSoupCan", "YcbMustardBottle",
    "YcbChipsCan", "YcbBanana", "YcbPowerDrill", "YcbStrawberry")}
"""Every mesh in ``data/ycb/``, all of which chapter 8 grasps in pybullet: the scored
ones (:data:`YCB_OBJECTS`) and those no primitive is right for (None: the mustard bottle,
the banana, the power drill and the nearly round strawberry; any grasp that lifts them
counts). The order is part of each trial's seed (:func:`repro.sim.trial.run_mesh_trial`):
new meshes go at the end, so the trials of the others stay as they were."""

MESH_FILE = "textured_simple_reoriented.obj"
COLLISION_FILE = "collision_vhacd.obj"
"""Per object: the visual mesh (rays are cast against it) and its convex decomposition
(V-HACD, in the same file frame: pybullet's collision shape)."""


class MeshError(ValueError):
    """A mesh file is missing or unreadable."""


@dataclasses.dataclass(frozen=True)
class EverydayConfig:
    """How everyday-object scenes are drawn.

    Attributes
    ----------
    n_objects : int
        Objects per scene.
    cylinder_share : float
        Probability that an object is the soup can (the only cylinder); the other
        objects are drawn evenly from the three box-like meshes, so that the two object
        primitives come about equally often.
    lying_share : float
        Probability that an object rests on a side face (a box) or on its side (the
        can) instead of standing as the mesh comes.
    label_angle : float
        Degrees within which a triangle normal must lie along (or, for a can's side,
        perpendicular to) an axis to be labelled.
    scale : float
        Every mesh is scaled by this factor (1: the objects' real sizes; the brick and
        the soup can are then smaller than any training object).
    scene : SceneConfig
        Camera, desk, noise and spacing; its size and object-count fields are unused.
    """

    n_objects: int = 10
    cylinder_share: float = 0.5
    lying_share: float = 0.5
    label_angle: float = 25.0
    scale: float = 1.0
    scene: SceneConfig = SceneConfig()

    def __post_init__(self) -> None:
        if isinstance(self.n_objects, bool) or not isinstance(self.n_objects, (int, np.integer)) or self.n_objects < 0:
            raise SceneError(f"n_objects must be a non-negative integer, got {self.n_objects!r}")
        for name in ("cylinder_share", "lying_share"):
            if not 0 <= getattr(self, name) <= 1:
                raise SceneError(f"{name} is a probability, got {getattr(self, name)}")
        if not 0 < self.label_angle < 45:
            raise SceneError(f"label_angle must lie in (0, 45) degrees, got {self.label_angle}")
        if not 0.1 <= self.scale <= 10:
            raise SceneError(f"scale must lie in [0.1, 10], got {self.scale}")


@dataclasses.dataclass(frozen=True, eq=False)
class Mesh:
    """A mesh in its own frame: ``vertices`` (V x 3, metres), ``triangles`` (T x 3)."""

    name: str
    primitive: ObjectPrimitive | None
    """The primitive the object is scored against; None for the mustard bottle."""
    vertices: np.ndarray
    triangles: np.ndarray
    face: np.ndarray
    """Face index of every triangle (box: 0..5 for +x, -x, +y, -y, +z, -z; can: 0 side,
    1 top, 2 bottom), -1 where none."""
    surface: np.ndarray
    """Surface primitive of every triangle, -1 where none."""
    scale: float = 1.0
    file_rotation: np.ndarray = dataclasses.field(default_factory=lambda: np.eye(3))
    file_offset: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    """The files' vertices ``v`` are ``scale * file_rotation @ v + file_offset`` here (the
    collision mesh, not loaded here, is placed with the same transform)."""
    source: str = ""
    """The visual mesh file of a user's mesh (:func:`repro.user_mesh.load_mesh_file`); empty for the YCB
    meshes, whose files :func:`mesh_file` finds by name."""
    collision: str = ""
    """The collision mesh file of a user's mesh; empty: the visual mesh collides (pybullet
    takes the convex hull of a moving mesh)."""

    @property
    def extents(self) -> np.ndarray:
        """Bounding-box edges along the mesh axes (metres)."""
        return self.vertices.max(0) - self.vertices.min(0)


def triangle_normals(vertices: np.ndarray, triangles: np.ndarray):
    """Unit normals and areas of the triangles."""
    v = np.asarray(vertices, np.float64)
    t = np.asarray(triangles)
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    area = np.linalg.norm(n, axis=1)
    return n / np.maximum(area, 1e-18)[:, None], area / 2


def canonical_yaw(normals: np.ndarray, areas: np.ndarray, band: float = 20.0) -> float:
    """Angle (radians) about the vertical of a box's side faces, modulo 90 degrees.

    Area-weighted mean of four times the azimuth of the near-horizontal normals (so that
    the four side directions of a box fall on one angle), divided by four.

    Examples
    --------
    >>> a = np.radians([10, 100, 190, 280])
    >>> n = np.c_[np.cos(a), np.sin(a), np.zeros(4)]
    >>> round(math.degrees(canonical_yaw(n, np.ones(4))), 6)
    10.0
    """
    hor = np.abs(normals[:, 2]) < math.sin(math.radians(band))
    phi = np.arctan2(normals[hor, 1], normals[hor, 0])
    w = areas[hor]
    return float(math.atan2((w * np.sin(4 * phi)).sum(), (w * np.cos(4 * phi)).sum()) / 4)


def label_triangles(normals: np.ndarray, primitive: ObjectPrimitive, angle: float = 25.0):
    """Face index and surface primitive of every triangle from its normal (module notes)."""
    c = math.cos(math.radians(angle))
    n = len(normals)
    face = np.full(n, NONE, np.int8)
    surf = np.full(n, NONE, np.int8)
    if primitive == ObjectPrimitive.CYLINDER:
        z = normals[:, 2]
        cap = np.abs(z) > c
        side = np.abs(z) < math.sin(math.radians(angle))
        face[side], surf[side] = 0, SurfacePrimitive.CYLINDRICAL_SURFACE
        face[cap] = np.where(z[cap] > 0, 1, 2)
        surf[cap] = SurfacePrimitive.DISK
    else:
        k = np.abs(normals).argmax(1)
        along = np.abs(normals[np.arange(n), k]) > c
        face[along] = 2 * k[along] + (normals[np.arange(n), k][along] < 0)
        surf[along] = SurfacePrimitive.RECTANGLE
    return face, surf


@functools.lru_cache(maxsize=16)
def load_mesh(name: str, angle: float = 25.0, scale: float = 1.0) -> Mesh:
    """One of :data:`GRASP_OBJECTS` from ``data/ycb/<name>/``, in its own frame, labelled, scaled.

    The mustard bottle is turned like a box but left unlabelled (no surface primitive).

    Raises
    ------
    MeshError
        Unknown name, missing or unreadable file.
    """
    f = mesh_file(name)
    v, t = read_mesh(f)
    if len(v) < 4 or len(t) < 4:
        raise MeshError(f"{f} holds no usable mesh ({len(v)} vertices, {len(t)} triangles)")
    return mesh_in_own_frame(name, GRASP_OBJECTS[name], v, t, scale, angle)


def mesh_in_own_frame(name: str, primitive: ObjectPrimitive | None, v: np.ndarray, t: np.ndarray,
                      scale: float = 1.0, angle: float = 25.0, **files) -> Mesh:
    """A file's vertices ``v`` and triangles ``t`` as a :class:`Mesh` in its own frame:
    turned about the vertical so that a box's side faces look along the axes (not a
    cylinder), centred on its bounding box, scaled, and labelled from the triangle
    normals unless ``primitive`` is None. ``files``: :class:`Mesh`'s ``source`` and
    ``collision`` for a user's mesh."""
    R = np.eye(3)
    if primitive != ObjectPrimitive.CYLINDER:   # turn the side faces onto the axes
        a = -canonical_yaw(*triangle_normals(v, t))
        R = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
    v = v @ R.T
    centre = (v.max(0) + v.min(0)) / 2
    v = scale * (v - centre)
    if primitive is None:
        face = surf = np.full(len(t), NONE, np.int8)
    else:
        face, surf = label_triangles(triangle_normals(v, t)[0], primitive, angle)
    return Mesh(name, primitive, v, t, face, surf, float(scale), R, -scale * centre, **files)


def mesh_file(name: str, which: str = MESH_FILE):
    """Path of ``data/ycb/<name>/<which>`` (``which``: :data:`MESH_FILE` or :data:`COLLISION_FILE`;
    the collision mesh stands in for a visual mesh that is not shipped).

    Raises
    ------
    MeshError
        Unknown name or missing file.
    """
    if name not in GRASP_OBJECTS:
        raise MeshError(f"unknown everyday object {name!r}; known: {', '.join(GRASP_OBJECTS)}")
    f = paths.data_dir() / "ycb" / name / which
    if which == MESH_FILE and not f.is_file() and f.with_name(COLLISION_FILE).is_file():
        f = f.with_name(COLLISION_FILE)    # the chips can and the strawberry ship their convex hull alone
    if not f.is_file():
        raise MeshError(f"mesh file {f} is missing (data/ycb/ ships with the repository)")
    return f


def mesh_paths(mesh: Mesh) -> tuple[str, str]:
    """``(visual, collision)`` files of a mesh: a user's own, or the YCB files in ``data/ycb/``."""
    if mesh.source:
        return mesh.source, mesh.collision or mesh.source
    return str(mesh_file(mesh.name, MESH_FILE)), str(mesh_file(mesh.name, COLLISION_FILE))


_LIE = {  # rotations that put another axis of the mesh up
    "x up": np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]),
    "y up": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
}


def rest_pose(rng: np.random.Generator, mesh: Mesh, lying_share: float) -> np.ndarray:
    """A random yaw; with probability ``lying_share`` the mesh first lies on a side
    (a can on its side, anything else on one of two side faces)."""
    a = rng.uniform(0, 2 * math.pi)
    yaw = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
    if rng.random() < lying_share:
        lie = _LIE["x up"] if mesh.primitive == ObjectPrimitive.CYLINDER else _LIE[("x up", "y up")[rng.integers(2)]]
        return yaw @ lie
    return yaw


def resting_spec(mesh: Mesh, R: np.ndarray, xy) -> ObjectSpec:
    """The mesh turned by ``R`` with its lowest vertex on the desk at ``xy``, as its
    bounding box (scored primitive; a box for the unscored bottle)."""
    z = -(mesh.vertices @ R.T)[:, 2].min()
    return ObjectSpec(mesh.primitive or ObjectPrimitive.HEXAHEDRON, mesh.extents, _pose(R, [xy[0], xy[1], z]))


def resting_shape(mesh: Mesh, cfg: EverydayConfig = EverydayConfig()):
    """A ``shape(rng, xy)`` for :func:`repro.scene.place_objects`: the mesh in a random
    resting pose (:func:`rest_pose`) at ``xy``, or None where it would overhang the desk."""
    def shape(rng, xy):
        R = rest_pose(rng, mesh, cfg.lying_share)
        if np.any(np.abs(xy) > cfg.scene.desk_half_size - mesh.extents.max()):
            return None
        return resting_spec(mesh, R, xy)
    return shape


def sample_everyday_scene(rng: np.random.Generator, cfg: EverydayConfig = EverydayConfig()):
    """Camera and ``cfg.n_objects`` meshes on the desk, placed as primitives are placed.

    :func:`repro.scene.place_objects` does the placing: no two footprints within
    ``min_gap``, every object inside the image, no projected bounding boxes overlapping.
    Returns the :class:`~repro.scene.SceneSpec` (objects as their bounding boxes, which is
    what placement and the silhouette test need) and the mesh name of each object.
    """
    sc = cfg.scene
    boxes = [n for n, p in YCB_OBJECTS.items() if p == ObjectPrimitive.HEXAHEDRON]
    cans = [n for n, p in YCB_OBJECTS.items() if p == ObjectPrimitive.CYLINDER]
    names: list[str] = []

    def shapes(rng):
        names[:] = [cans[rng.integers(len(cans))] if rng.random() < cfg.cylinder_share
                    else boxes[rng.integers(len(boxes))] for _ in range(int(cfg.n_objects))]
        return [resting_shape(load_mesh(n, cfg.label_angle, cfg.scale), cfg) for n in names]

    spec = place_objects(rng, sc, shapes)
    return spec, list(names)


def render_everyday_scan(spec: SceneSpec, names, cfg: EverydayConfig = EverydayConfig(),
                         rng: np.random.Generator | None = None) -> Scan:
    """Ray-cast the meshes and the desk, add Kinect V2 noise, label every pixel.

    ``names``: per object of ``spec``, a YCB mesh name (:data:`GRASP_OBJECTS`) or a
    :class:`Mesh` (e.g. a user's, :func:`repro.user_mesh.load_mesh_file`). The labels have the layout of
    :func:`repro.scene.render_scan` (``object_id``, ``surface_id``, ``surface_primitive``,
    ``object_primitive``), so the experiment code scores these scans like the simulated ones.
    """
    o3d = open3d()
    sc, intr = cfg.scene, cfg.scene.intrinsics
    if sc.noise.enabled and rng is None:
        raise ValueError("render_everyday_scan needs an rng when noise is enabled")
    T_cw = np.linalg.inv(spec.T_world_camera)
    h, w = intr.height, intr.width
    rays, ray_norm, plane, depth, cos_theta, _ = desk_depth(spec.T_world_camera, intr, sc.desk_half_size)

    meshes = [n if isinstance(n, Mesh) else load_mesh(n, cfg.label_angle, cfg.scale) for n in names]
    names = [m.name for m in meshes]
    scene = o3d.t.geometry.RaycastingScene()
    for o, mesh in zip(spec.objects, meshes):
        T = T_cw @ o.T_world_object
        v = mesh.vertices @ T[:3, :3].T + T[:3, 3]
        scene.add_triangles(o3d.core.Tensor(v.astype(np.float32)),
                            o3d.core.Tensor(mesh.triangles.astype(np.uint32)))
    unit = rays / ray_norm[:, None]
    hit = scene.cast_rays(o3d.core.Tensor(np.c_[np.zeros_like(unit), unit].astype(np.float32)))
    t_hit = hit["t_hit"].numpy().astype(np.float64)
    gid = hit["geometry_ids"].numpy().astype(np.int64)
    pid = hit["primitive_ids"].numpy().astype(np.int64)
    nrm = hit["primitive_normals"].numpy().astype(np.float64)
    z_hit = t_hit * unit[:, 2]
    obj_hit = np.isfinite(t_hit) & (z_hit < depth)
    owner = np.full(h * w, NONE, np.int32)
    face = np.full(h * w, NONE, np.int32)
    sprim = np.full(h * w, NONE, np.int8)
    idx = np.flatnonzero(obj_hit)
    owner[idx] = gid[idx]
    depth[idx] = z_hit[idx]
    cos_theta[idx] = np.abs(np.einsum("ij,ij->i", unit[idx], nrm[idx]))
    for i, mesh in enumerate(meshes):
        sel = idx[gid[idx] == i]
        face[sel] = mesh.face[pid[sel]]
        sprim[sel] = mesh.surface[pid[sel]]
    depth[~np.isfinite(depth)] = np.nan
    theta = np.arccos(np.clip(cos_theta, 0.0, 1.0)).reshape(h, w)
    points, keep = apply_kinect_noise(depth.reshape(h, w), theta, intr, rng, sc.noise)
    keep = keep.ravel()
    obj = np.where(keep & (owner >= 0), owner, NONE).astype(np.int32)
    surf = np.where((obj >= 0) & (face >= 0), SURFACES_PER_OBJECT * obj + face, NONE).astype(np.int32)
    sprim = np.where(obj >= 0, sprim, NONE).astype(np.int8)
    prim_of = np.array([NONE if m.primitive is None else int(m.primitive) for m in meshes] + [NONE], np.int8)
    oprim = prim_of[obj]
    shade = np.clip(cos_theta, 0, 1)
    colour = np.where(obj[:, None] >= 0, [0.85, 0.45, 0.2], [0.72, 0.58, 0.42]) * (0.55 + 0.45 * shade)[:, None]
    rgb = (255 * colour).astype(np.uint8).reshape(h, w, 3)
    objects = [dict(o.to_dict(), mesh=n, primitive=m.primitive.label if m.primitive is not None else "none")
               for o, n, m in zip(spec.objects, names, meshes)]
    meta = {"objects": objects, "desk_plane": plane.tolist(), "noise": dataclasses.asdict(sc.noise),
            "source": "YCB meshes (data/ycb)"}
    return Scan(points=points, intrinsics=intr, T_world_camera=spec.T_world_camera,
                labels={"object_id": obj.reshape(h, w), "surface_id": surf.reshape(h, w),
                        "surface_primitive": sprim.reshape(h, w), "object_primitive": oprim.reshape(h, w)},
                rgb=rgb, meta=meta)


EVERYDAY_SEED_BASE = EVERYDAY_TEST.start
"""Everyday-object scenes use seeds from here on, apart from every training and test seed."""


def simulate_everyday(seed: int, cfg: EverydayConfig = EverydayConfig()) -> Scan:
    """One everyday-object scan from one seed (the same seed gives the same scan).

    Examples
    --------
    >>> scan = simulate_everyday(0, EverydayConfig(n_objects=2))
    >>> [o["mesh"] for o in scan.meta["objects"]]
    ['YcbCrackerBox', 'YcbChipsCan']
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SceneError(f"seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng(EVERYDAY_SEED_BASE + int(seed))
    spec, names = sample_everyday_scene(rng, cfg)
    scan = render_everyday_scan(spec, names, cfg, rng)
    scan.meta["seed"] = int(seed)
    return scan
