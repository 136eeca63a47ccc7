"""Simulated scenes where objects touch, stand on and hide one another (stable poses from physics).

The scenes of :mod:`repro.scene` follow the paper's test set: no object touches or hides
another. Real table tops are not like that, and an object split that only ever saw gaps
cannot be judged on them. A contact scene is made of a few *groups*, each put down at a
desk point under a random pixel:

- **stack**: a smaller box on a box (random yaw and offset on the top face);
- **side by side**: two or three boxes or standing cylinders in a row, touching, each
  turned by up to 20 degrees (or, in a third of the rows, **aligned**: boxes of one
  yaw, whose fronts may continue each other in one plane — a case no geometric split
  can resolve);
- **single**: one object alone, as in the paper's scenes.

The groups are let fall a millimetre and settle under pybullet physics (its own client,
never the implicit one), so every pose is a stable resting pose with real contact. Groups
may hide one another in the image (only the view and the desk bound them). The settled
objects are then rendered by :func:`repro.scene.render_scan` with the same sensor model
and exact per-pixel ground truth as every other scan.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.spatial.transform import Rotation

from .io import quiet_c_output
from .primitives import ObjectPrimitive
from .scene import (ObjectSpec, SceneConfig, SceneError, SceneSpec, _pose, render_scan, sample_camera,
                    sample_shape)

KINDS = ("stack", "side by side", "single")
"""Kinds of group; a side-by-side row is reported as ``"aligned row"`` when its boxes share one yaw."""


@dataclasses.dataclass(frozen=True)
class ContactConfig:
    """How contact scenes are drawn (our choices; the paper has none).

    Attributes
    ----------
    scene : SceneConfig
        Sensor, noise, camera range and the object size range.
    n_groups : int
        Groups per scene.
    kinds : tuple of float
        Probabilities of a stack, a side-by-side group and a single object.
    settle_s : float
        Simulated seconds the objects settle for.
    """

    scene: SceneConfig = SceneConfig(n_objects=0)
    n_groups: int = 4
    kinds: tuple = (0.4, 0.4, 0.2)
    settle_s: float = 1.5

    def __post_init__(self) -> None:
        if self.n_groups < 1:
            raise SceneError(f"n_groups must be >= 1, got {self.n_groups}")
        if len(self.kinds) != len(KINDS) or min(self.kinds) < 0 or not math.isclose(sum(self.kinds), 1.0):
            raise SceneError(f"kinds are the probabilities of {KINDS} and must sum to 1, got {self.kinds}")
        if not self.settle_s > 0:
            raise SceneError(f"settle_s must be > 0, got {self.settle_s}")


def _yaw(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _standing(rng: np.random.Generator, prim: ObjectPrimitive, cfg: SceneConfig):
    """Extents of a box or a standing cylinder from the size range (no lying cylinders: they roll)."""
    for _ in range(100):
        extents, R = sample_shape(rng, prim, cfg)
        if prim != ObjectPrimitive.CYLINDER or abs(R[2, 2]) > 0.5:
            return extents
    raise SceneError("no standing cylinder in 100 draws")         # pragma: no cover - probability ~0


def sample_group(rng: np.random.Generator, kind: str, xy, cfg: SceneConfig) -> list:
    """The objects of one group at desk point ``xy`` (before settling; bottoms 1 mm above their support)."""
    drop = 0.001
    if kind == "stack":
        lower = _standing(rng, ObjectPrimitive.HEXAHEDRON, cfg)
        upper = _standing(rng, ObjectPrimitive.HEXAHEDRON, cfg)
        upper[:2] = np.minimum(upper[:2], 0.8 * lower[:2])         # fits on the lower box's top
        upper[2] = min(upper[2], lower[2])
        a = rng.uniform(0, 2 * math.pi)
        off = rng.uniform(-0.5, 0.5, 2) * np.maximum(lower[:2] - upper[:2], 0) / 2
        base = _pose(_yaw(a), [xy[0], xy[1], lower[2] / 2 + drop])
        top = _pose(_yaw(a + rng.uniform(-0.6, 0.6)),
                    [*(np.array(xy) + _yaw(a)[:2, :2] @ off), lower[2] + upper[2] / 2 + 2 * drop])
        return [ObjectSpec(ObjectPrimitive.HEXAHEDRON, lower, base),
                ObjectSpec(ObjectPrimitive.HEXAHEDRON, upper, top)]
    if kind in ("side by side", "aligned row"):
        n = 2 + int(rng.random() < 0.3)
        prims = [ObjectPrimitive(int(p)) for p in rng.choice([0, 0, 1], n)]       # boxes twice as often
        direction = rng.uniform(0, 2 * math.pi)
        d = np.array([math.cos(direction), math.sin(direction)])
        out, along = [], 0.0
        for i, prim in enumerate(prims):
            e = _standing(rng, prim, cfg)
            turn = 0.0 if kind == "aligned row" else rng.uniform(-0.35, 0.35)
            a = direction + turn if prim == ObjectPrimitive.HEXAHEDRON else rng.uniform(0, 2 * math.pi)
            # half the object's extent along the row (a turned box's footprint projected on d)
            half = 0.5 * (abs(math.cos(turn)) * e[0] + abs(math.sin(turn)) * e[1]) \
                if prim == ObjectPrimitive.HEXAHEDRON else e[0] / 2
            if i:
                along += half
            centre = np.array(xy) + d * along + rng.uniform(-0.02, 0.02) * np.array([-d[1], d[0]])
            out.append(ObjectSpec(prim, e, _pose(_yaw(a), [centre[0], centre[1], e[2] / 2 + drop])))
            along += half
        return out
    prim = ObjectPrimitive(int(rng.integers(3)))
    e = _standing(rng, prim, cfg) if prim != ObjectPrimitive.SPHERE else sample_shape(rng, prim, cfg)[0]
    return [ObjectSpec(prim, e, _pose(_yaw(rng.uniform(0, 2 * math.pi)), [xy[0], xy[1], e[2] / 2 + drop]))]


def settle(objects: list, seconds: float = 1.5, dt: float = 1 / 240) -> list:
    """The objects after ``seconds`` under gravity on the desk (pybullet, own client): stable poses."""
    with quiet_c_output():
        import pybullet
        from pybullet_utils import bullet_client

        c = bullet_client.BulletClient(connection_mode=pybullet.DIRECT)
    try:
        c.setGravity(0, 0, -9.81)
        c.setTimeStep(dt)
        desk = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[5, 5, 0.05])
        c.createMultiBody(0, desk, basePosition=[0, 0, -0.05])
        bodies = []
        for o in objects:
            e = np.asarray(o.extents)
            if o.primitive == ObjectPrimitive.HEXAHEDRON:
                col = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=(e / 2).tolist())
            elif o.primitive == ObjectPrimitive.CYLINDER:
                col = c.createCollisionShape(pybullet.GEOM_CYLINDER, radius=e[0] / 2, height=e[2])
            else:
                col = c.createCollisionShape(pybullet.GEOM_SPHERE, radius=e[0] / 2)
            quat = Rotation.from_matrix(o.T_world_object[:3, :3]).as_quat().tolist()
            b = c.createMultiBody(0.3, col, basePosition=o.T_world_object[:3, 3].tolist(), baseOrientation=quat)
            c.changeDynamics(b, -1, lateralFriction=0.8, rollingFriction=0.002, spinningFriction=0.002,
                             linearDamping=0.2, angularDamping=0.2)
            bodies.append(b)
        for _ in range(int(round(seconds / dt))):
            c.stepSimulation()
        out = []
        for o, b in zip(objects, bodies):
            pos, quat = c.getBasePositionAndOrientation(b)
            out.append(dataclasses.replace(o, T_world_object=_pose(Rotation.from_quat(quat).as_matrix(), pos)))
        return out
    finally:
        c.disconnect()


def sample_contact_scene(rng: np.random.Generator, cfg: ContactConfig = ContactConfig(), attempts: int = 200):
    """A camera and ``cfg.n_groups`` settled groups in view (see the module docstring), and
    the kind of group of each object.

    Raises
    ------
    SceneError
        The groups could not be put in view on the desk within ``attempts`` tries each.
    """
    sc = cfg.scene
    intr = sc.intrinsics
    for _ in range(sc.restarts):
        T_wc = sample_camera(rng, sc)
        T_cw = np.linalg.inv(T_wc)
        objects, centres, kinds = [], [], []
        for _ in range(cfg.n_groups):
            kind = KINDS[int(rng.choice(len(KINDS), p=cfg.kinds))]
            if kind == "side by side" and rng.random() < 1 / 3:
                kind = "aligned row"
            for _ in range(attempts):
                u, v = rng.uniform([0.2 * intr.width, 0.2 * intr.height], [0.8 * intr.width, 0.8 * intr.height])
                ray = T_wc[:3, :3] @ np.array([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, 1.0])
                if ray[2] >= -1e-6:
                    continue
                xy = (T_wc[:3, 3] + ray * (-T_wc[2, 3] / ray[2]))[:2]
                group = sample_group(rng, kind, xy, sc)
                corners = np.concatenate([o.corners_world() for o in group])
                cam = corners @ T_cw[:3, :3].T + T_cw[:3, 3]
                uv = cam[:, :2] / cam[:, 2:] * [intr.fx, intr.fy] + [intr.cx, intr.cy]
                inside = (cam[:, 2] > 0.3).all() and (uv >= 4).all() and (uv[:, 0] < intr.width - 4).all() \
                    and (uv[:, 1] < intr.height - 4).all()
                radius = np.linalg.norm(corners[:, :2] - corners[:, :2].mean(0), axis=1).max()
                apart = all(np.linalg.norm(corners[:, :2].mean(0) - c) > radius + r + 0.03 for c, r in centres)
                if inside and apart:
                    objects += group
                    kinds += [kind] * len(group)
                    centres.append((corners[:, :2].mean(0), radius))
                    break
            else:
                break
        else:
            return SceneSpec(T_wc, tuple(settle(objects, cfg.settle_s))), kinds
    raise SceneError(f"could not put {cfg.n_groups} contact groups in view after {sc.restarts} cameras; "
                     "ask for fewer groups or a larger camera distance")


def simulate_contact(seed: int, cfg: ContactConfig = ContactConfig()):
    """One contact scan from one seed (same seed, same scan), with exact ground truth.

    Examples
    --------
    >>> scan = simulate_contact(3_000_000, ContactConfig(n_groups=2))
    >>> scan.points.shape, scan.meta["contact"]
    ((424, 512, 3), True)
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SceneError(f"seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng(int(seed))
    spec, kinds = sample_contact_scene(rng, cfg)
    scan = render_scan(spec, cfg.scene, rng)
    scan.meta.update(seed=int(seed), contact=True, n_groups=cfg.n_groups, kinds=kinds)
    return scan
