"""The simulated world of a grasp trial: desk, JACO2 arm and the one object to grasp.

The object is a :class:`PrimitiveObject` (chapter 7) or a :class:`MeshObject` (a YCB mesh,
chapter 8); both say how they collide, settle and are scanned, so the trial itself never
asks which kind it holds.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial.transform import Rotation

from ..primitives import ObjectPrimitive
from ..scene import ObjectSpec, SceneConfig, SceneSpec, render_scan, resting_height
from .robot import HOME, Jaco2, new_client
from .settings import TrialConfig


class World:
    """Desk, arm and one object in their own pybullet client."""

    def __init__(self, cfg: TrialConfig = TrialConfig()) -> None:
        self.cfg = cfg
        self.client = new_client()
        c = self.client
        import pybullet as p

        self._p = p
        c.setGravity(0, 0, -9.81)
        c.setTimeStep(cfg.dt)
        # contact pairs in a fixed order: without it the order follows the bodies this
        # world made and removed before, and a mesh trial came out of a world that had run
        # two other trials differently (a power drill lifted 11 against 17 cm)
        c.setPhysicsEngineParameter(deterministicOverlappingPairs=1)
        desk_half = [0.75, 0.6, 0.02]
        col = c.createCollisionShape(p.GEOM_BOX, halfExtents=desk_half)
        vis = c.createVisualShape(p.GEOM_BOX, halfExtents=desk_half, rgbaColor=[0.72, 0.58, 0.42, 1])
        self.desk = c.createMultiBody(0, col, vis, basePosition=[-0.2, 0, -0.02])
        c.changeDynamics(self.desk, -1, lateralFriction=0.6)
        self.arm = Jaco2(c, cfg.arm)
        self.object = None
        self.spec = None
        self.thing = None                   # what was placed last (PrimitiveObject or MeshObject)
        self._mesh_shapes: dict = {}        # mesh name and scale -> (collision, visual) shape ids, made once

    def close(self) -> None:
        """Disconnect the client."""
        if self.client is not None:
            self.client.disconnect()
            self.client = None

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def place(self, thing) -> int:
        """Put ``thing`` (a :class:`PrimitiveObject` or a :class:`MeshObject`) on the desk; the arm goes home.

        It replaces the previous object, in the pose of ``thing.spec``.
        """
        c = self.client
        if self.object is not None:
            c.removeBody(self.object)
        spec = thing.spec
        col, vis = thing.shapes(self)
        quat = Rotation.from_matrix(spec.T_world_object[:3, :3]).as_quat().tolist()
        self.object = c.createMultiBody(self.cfg.mass, col, vis, basePosition=spec.T_world_object[:3, 3].tolist(),
                                        baseOrientation=quat)
        c.changeDynamics(self.object, -1, lateralFriction=self.cfg.friction, spinningFriction=0.002,
                         rollingFriction=0.0005 if spec.primitive == ObjectPrimitive.SPHERE else 0.0)
        self.spec, self.thing = spec, thing
        self.arm.reset(HOME)
        return self.object

    def mesh_shapes(self, mesh):
        """Collision and visual shape of a mesh (YCB or a user's) in its own frame (made on first use in this world)."""
        key = (mesh.name, mesh.scale, mesh.source)
        if key not in self._mesh_shapes:
            from ..everyday import mesh_paths

            visual, collision = mesh_paths(mesh)

            c, p = self.client, self._p
            frame = dict(meshScale=[mesh.scale] * 3)
            turn = Rotation.from_matrix(mesh.file_rotation).as_quat().tolist()
            col = c.createCollisionShape(p.GEOM_MESH, fileName=collision,
                                         collisionFramePosition=mesh.file_offset.tolist(),
                                         collisionFrameOrientation=turn, **frame)
            vis = c.createVisualShape(p.GEOM_MESH, fileName=visual,
                                      visualFramePosition=mesh.file_offset.tolist(), visualFrameOrientation=turn,
                                      rgbaColor=[0.85, 0.45, 0.2, 1], **frame)
            self._mesh_shapes[key] = col, vis
        return self._mesh_shapes[key]

    def step(self, n: int) -> None:
        """Advance the physics ``n`` steps."""
        for _ in range(n):
            self.client.stepSimulation()

    def object_pose(self) -> np.ndarray:
        """The object's pose now (4 x 4, world frame)."""
        pos, quat = self.client.getBasePositionAndOrientation(self.object)
        T = np.eye(4)
        T[:3, :3] = Rotation.from_quat(quat).as_matrix()
        T[:3, 3] = pos
        return T

    def object_bottom(self) -> float:
        """Height of the object's lowest point above the desk, from its shape in its pose now.

        Not pybullet's bounding box: for a mesh (a compound of convex hulls) that box
        is each hull's box turned with the object and reached 1-3 cm below the desk
        while the object rested on it, so an object lifted 13 cm scored as lifted 10.
        """
        return self.thing.lowest_point(self.object_pose())

    def snapshot(self, width: int = 320, height: int = 240, eye=(0.25, -0.45, 0.35), target=(-0.05, 0.0, 0.1)):
        """An RGB picture of the scene (TinyRenderer)."""
        c, p = self.client, self._p
        view = c.computeViewMatrix(list(eye), list(target), [0, 0, 1])
        proj = c.computeProjectionMatrixFOV(55, width / height, 0.05, 5.0)
        _, _, rgba, _, _ = c.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER)
        return np.asarray(rgba, np.uint8).reshape(height, width, 4)[..., :3].copy()


@dataclasses.dataclass(frozen=True)
class PrimitiveObject:
    """A primitive object to grasp: a box, cylinder or sphere of ``spec`` (chapter 7).

    What is grasped is one of two kinds with the same interface (:class:`PrimitiveObject`,
    :class:`MeshObject`): its pose and size (``spec``), the primitive it is scored against
    (``truth``), its shapes in a :class:`World`, how long it settles and how it is scanned.
    """

    spec: ObjectSpec
    name: str = ""                       # no mesh
    settle_steps: int = 60

    @property
    def truth(self) -> str:
        return self.spec.primitive.label

    def shapes(self, world: "World"):
        """pybullet collision and visual shapes of the primitive."""
        c, p, spec = world.client, world._p, self.spec
        e = np.asarray(spec.extents)
        rgba = {ObjectPrimitive.HEXAHEDRON: [0.85, 0.2, 0.2, 1], ObjectPrimitive.CYLINDER: [0.2, 0.75, 0.3, 1],
                ObjectPrimitive.SPHERE: [0.2, 0.4, 0.9, 1]}[spec.primitive]
        if spec.primitive == ObjectPrimitive.HEXAHEDRON:
            return (c.createCollisionShape(p.GEOM_BOX, halfExtents=(e / 2).tolist()),
                    c.createVisualShape(p.GEOM_BOX, halfExtents=(e / 2).tolist(), rgbaColor=rgba))
        if spec.primitive == ObjectPrimitive.CYLINDER:
            return (c.createCollisionShape(p.GEOM_CYLINDER, radius=e[0] / 2, height=e[2]),
                    c.createVisualShape(p.GEOM_CYLINDER, radius=e[0] / 2, length=e[2], rgbaColor=rgba))
        return (c.createCollisionShape(p.GEOM_SPHERE, radius=e[0] / 2),
                c.createVisualShape(p.GEOM_SPHERE, radius=e[0] / 2, rgbaColor=rgba))

    def lowest_point(self, T: np.ndarray) -> float:
        """Height of the lowest point of the primitive in pose ``T`` (world, 4 x 4).

        Examples
        --------
        >>> spec = ObjectSpec(ObjectPrimitive.HEXAHEDRON, np.array([0.1, 0.2, 0.3]), np.eye(4))
        >>> PrimitiveObject(spec).lowest_point(np.eye(4))
        -0.15
        """
        s = self.spec
        return float(T[2, 3] - resting_height(s.primitive, s.extents, T[:3, :3]))

    def settled(self, world: "World") -> "PrimitiveObject":
        """The object after settling: a primitive stays as drawn (it rests exactly)."""
        return self

    def scan(self, T_world_camera: np.ndarray, cfg: SceneConfig, rng: np.random.Generator):
        """The sensor's scan of the object on the desk."""
        return render_scan(SceneSpec(T_world_camera, (self.spec,)), cfg, rng)


@dataclasses.dataclass(frozen=True)
class MeshObject:
    """A YCB mesh to grasp (chapter 8): its convex decomposition collides, its visual mesh is scanned.

    ``truth`` is the primitive it is scored against, ``"any"`` for a mesh with none (the
    mustard bottle: no primitive is wrong for it).
    """

    mesh: object                          # repro.everyday.Mesh
    spec: ObjectSpec
    settle_steps: int = 240

    @property
    def name(self) -> str:
        return self.mesh.name

    @property
    def truth(self) -> str:
        return self.mesh.primitive.label if self.mesh.primitive is not None else "any"

    def shapes(self, world: "World"):
        """pybullet collision (V-HACD) and visual shapes of the mesh."""
        return world.mesh_shapes(self.mesh)

    def lowest_point(self, T: np.ndarray) -> float:
        """Height of the lowest vertex of the mesh in pose ``T`` (world, 4 x 4)."""
        return float((self.mesh.vertices @ T[2, :3]).min() + T[2, 3])

    def settled(self, world: "World") -> "MeshObject":
        """The mesh in the pose it came to rest in (it may tip or roll a little)."""
        return dataclasses.replace(self, spec=dataclasses.replace(self.spec, T_world_object=world.object_pose()))

    def scan(self, T_world_camera: np.ndarray, cfg: SceneConfig, rng: np.random.Generator):
        """The sensor's scan, cast against the visual mesh in its settled pose."""
        from ..everyday import EverydayConfig, render_everyday_scan

        return render_everyday_scan(SceneSpec(T_world_camera, (self.spec,)),
                                    [self.mesh if self.mesh.source else self.mesh.name],
                                    EverydayConfig(scene=cfg), rng)
