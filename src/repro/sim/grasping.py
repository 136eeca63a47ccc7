"""The grasping experiment (paper Sec. 4.3, Figures 10 to 12) in pybullet.

One trial: one object of a given primitive is put on the desk in front of a JACO2 arm
(size from the paper's range, random yaw and position); an SR300-like sensor scans the
desk; the perception pipeline (:func:`repro.pipeline.approximate`) turns the scan into
ranked grasps; the best-ranked *feasible* grasp is executed:

1. **feasible** means, in rank order: the opening width the rules ask for fits the
   hand (``width <= opening - clearance``); inverse kinematics reaches the pre-grasp pose
   (``pregrasp`` metres back along the approach line) and every waypoint of the straight
   approach; the arm at the grasp pose, fingers open, keeps clear of the desk; and OMPL's
   RRTConnect finds a collision-free joint path from the parked arm to the pre-grasp pose.
   Both rolls of the two-finger hand (closing along ``+c`` or ``-c``) are tried.
2. The arm follows the planned path (kinematically: the path is collision-free, so no
   contact can happen on it), then, under physics, approaches along a straight line,
   closes the fingers with bounded torque, lifts the object 15 cm and holds it 2 s.
3. **Success**: the object's lowest point is at least 10 cm above the desk and the
   fingers still touch it.

A failed trial is put into the first category that applies (:data:`FAILURES`).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from scipy.spatial.transform import Rotation

from .. import grasp as grasp_rules
from ..camera import SR300, KinectV2Noise, look_at
from ..fitting import Fit
from ..primitives import ObjectPrimitive
from ..scene import ObjectSpec, SceneConfig, SceneError, SceneSpec, render_scan, resting_height, sample_shape
from . import planning
from .robot import HOME, IK_SEEDS, ArmConfig, Jaco2, new_client

FAILURES = ("no object found", "wrong primitive", "wider than the opening", "no reachable grasp",
            "desk collision on approach", "no finger contact", "slip during the lift")
"""Failure categories, in the order they are checked."""

SR300_NOISE = KinectV2Noise(min_range=0.2, max_range=1.5)
"""The SR300's working range (0.2-1.5 m) with the Kinect V2 noise model (our choice, see chapter 7)."""


@dataclasses.dataclass(frozen=True)
class TrialConfig:
    """One grasp trial's set-up (defaults: chapter 7).

    Attributes
    ----------
    size_min, size_max : tuple
        The paper's size range (width x height x depth, metres), as in :class:`repro.scene.SceneConfig`.
    graspable_only : bool
        Keep only draws whose narrowest rule grasp fits the hand with twice the clearance
        to spare (``opening - 2 clearance``), so a fit a few millimetres too large still passes.
        The paper's failure analysis implies its objects fitted the hand; most of the
        paper's size range does not fit the JACO2's two fingers (chapter 7 counts how much).
    opening : float
        The hand's widest opening (metres; :func:`repro.sim.robot.measure_opening` gives 0.120).
    clearance : float
        Margin between the needed width and the opening.
    position_jitter : float
        Object centre drawn uniformly within this distance of the desk point in front of the arm.
    eye, target : tuple
        Sensor position and the point it looks at (world, metres; the desk top is z = 0).
    mass : float
        Object mass (kg).
    friction : float
        Object's lateral friction coefficient.
    pregrasp : float
        Distance of the pre-grasp pose from the grasp pose along the approach line.
    grip_depth : float
        How far past the grasped surface the finger pads go (at most half the object's
        extent along the approach).
    lift : float
        Lift height (paper: not given; the issue's 15 cm).
    lift_speed : float
        Lift speed (m/s).
    hold_s : float
        Time the lifted object must stay in the hand.
    perception : str
        ``"network"`` (the paper's method) or ``"ground_truth"`` (the rules on the true
        shape: isolates the robot's own failures).
    desk_check : bool
        Reject a candidate whose grasp pose brings the hand within 3 mm of the desk
        (our addition; ``False`` executes the best-ranked reachable grasp as the paper
        did, desk collisions included: its Figure 12 A/B).
    """

    size_min: tuple = (0.10, 0.05, 0.10)
    size_max: tuple = (0.25, 0.17, 0.31)
    graspable_only: bool = True
    opening: float = 0.120
    clearance: float = 0.005
    position_jitter: float = 0.05
    eye: tuple = (-0.30, -0.40, 0.60)
    target: tuple = (0.0, 0.0, 0.04)
    mass: float = 0.2
    friction: float = 1.0
    pregrasp: float = 0.10
    grip_depth: float = 0.035
    lift: float = 0.15
    lift_speed: float = 0.15
    hold_s: float = 2.0
    success_height: float = 0.10
    perception: str = "network"
    desk_check: bool = True
    arm: ArmConfig = ArmConfig()
    planner: planning.PlannerConfig = planning.PlannerConfig()
    dt: float = 1.0 / 240.0

    def __post_init__(self) -> None:
        if self.perception not in ("network", "ground_truth"):
            raise ValueError(f"perception must be 'network' or 'ground_truth', got {self.perception!r}")
        if not 0 < self.clearance < self.opening:
            raise ValueError(f"need 0 < clearance < opening, got {self.clearance} and {self.opening}")
        for name in ("pregrasp", "grip_depth", "lift", "hold_s", "mass", "dt"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")

    def scene_config(self) -> SceneConfig:
        """The sensor and size settings as a :class:`~repro.scene.SceneConfig` (SR300, one object)."""
        return SceneConfig(n_objects=1, size_min=self.size_min, size_max=self.size_max, intrinsics=SR300,
                           noise=SR300_NOISE, desk_half_size=0.6)


@dataclasses.dataclass
class TrialResult:
    """What happened in one trial (``frames``: optional RGB snapshots for the book)."""

    seed: int
    primitive: str
    success: bool
    failure: str
    predicted: str
    extents: list
    grasp: dict | None
    lifted: float
    sim_time: float
    wall_time: float
    candidates_tried: int
    rejections: str = ""
    frames: list = dataclasses.field(default_factory=list)
    mesh: str = ""
    """The YCB mesh grasped (:func:`run_mesh_trial`); empty for a primitive."""

    def row(self) -> dict:
        """A flat row for a results table (a ``mesh`` column first for mesh trials)."""
        g = self.grasp or {}
        return {**({"mesh": self.mesh} if self.mesh else {}), "seed": self.seed, "primitive": self.primitive, "success": self.success, "failure": self.failure,
                "predicted": self.predicted, "extents": " ".join(f"{x:.3f}" for x in self.extents),
                "rule": g.get("rule", ""), "surface": g.get("surface", ""), "width": g.get("width", math.nan),
                "lifted": self.lifted, "candidates_tried": self.candidates_tried, "rejections": self.rejections,
                "sim_time": self.sim_time, "wall_time": self.wall_time}


def narrowest_width(primitive: ObjectPrimitive, extents) -> float:
    """The smallest opening the grasp rules can ask for on a resting object of this shape.

    A box's top or side grasps close across one of its horizontal edges; every grasp of a
    cylinder or sphere closes across its diameter.
    """
    e = np.asarray(extents, float)
    if ObjectPrimitive(primitive) == ObjectPrimitive.HEXAHEDRON:
        return float(min(e[0], e[1]))
    return float(e[0])


def sample_object(rng: np.random.Generator, primitive: ObjectPrimitive, cfg: TrialConfig = TrialConfig(),
                  tries: int = 2000) -> ObjectSpec:
    """Draw one object of ``primitive`` resting near the world origin (size, yaw, position)."""
    scfg = cfg.scene_config()
    limit = cfg.opening - 2 * cfg.clearance
    for _ in range(tries):
        extents, R = sample_shape(rng, primitive, scfg)
        if not cfg.graspable_only or narrowest_width(primitive, extents) <= limit:
            break
    else:
        raise SceneError(f"no {ObjectPrimitive(primitive).label} of the size range fits an opening of {limit} m "
                         f"in {tries} draws")
    x, y = desk_position(rng, cfg)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = [x, y, resting_height(primitive, extents, R)]
    return ObjectSpec(ObjectPrimitive(primitive), np.asarray(extents, float), T)


def desk_position(rng: np.random.Generator, cfg: TrialConfig = TrialConfig()) -> tuple:
    """An object centre on the desk, uniform within ``position_jitter`` of the origin."""
    r, a = cfg.position_jitter * math.sqrt(rng.random()), rng.uniform(0, 2 * math.pi)
    return r * math.cos(a), r * math.sin(a)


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
        desk_half = [0.75, 0.6, 0.02]
        col = c.createCollisionShape(p.GEOM_BOX, halfExtents=desk_half)
        vis = c.createVisualShape(p.GEOM_BOX, halfExtents=desk_half, rgbaColor=[0.72, 0.58, 0.42, 1])
        self.desk = c.createMultiBody(0, col, vis, basePosition=[-0.2, 0, -0.02])
        c.changeDynamics(self.desk, -1, lateralFriction=0.6)
        self.arm = Jaco2(c, cfg.arm)
        self.object = None
        self.spec = None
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

    def place(self, spec: ObjectSpec, mesh=None) -> int:
        """Put ``spec`` on the desk (replacing the previous object); the arm goes home.

        With ``mesh`` (a :class:`repro.everyday.Mesh`) the object is that YCB mesh in the
        pose of ``spec``: its convex decomposition collides, its visual mesh is drawn.
        """
        c, p = self.client, self._p
        if self.object is not None:
            c.removeBody(self.object)
        e = np.asarray(spec.extents)
        rgba = [0.85, 0.2, 0.2, 1] if spec.primitive == ObjectPrimitive.HEXAHEDRON else (
            [0.2, 0.75, 0.3, 1] if spec.primitive == ObjectPrimitive.CYLINDER else [0.2, 0.4, 0.9, 1])
        if mesh is not None:
            col, vis = self._mesh_shape(mesh)
        elif spec.primitive == ObjectPrimitive.HEXAHEDRON:
            col = c.createCollisionShape(p.GEOM_BOX, halfExtents=(e / 2).tolist())
            vis = c.createVisualShape(p.GEOM_BOX, halfExtents=(e / 2).tolist(), rgbaColor=rgba)
        elif spec.primitive == ObjectPrimitive.CYLINDER:
            col = c.createCollisionShape(p.GEOM_CYLINDER, radius=e[0] / 2, height=e[2])
            vis = c.createVisualShape(p.GEOM_CYLINDER, radius=e[0] / 2, length=e[2], rgbaColor=rgba)
        else:
            col = c.createCollisionShape(p.GEOM_SPHERE, radius=e[0] / 2)
            vis = c.createVisualShape(p.GEOM_SPHERE, radius=e[0] / 2, rgbaColor=rgba)
        quat = Rotation.from_matrix(spec.T_world_object[:3, :3]).as_quat().tolist()
        self.object = c.createMultiBody(self.cfg.mass, col, vis, basePosition=spec.T_world_object[:3, 3].tolist(),
                                        baseOrientation=quat)
        c.changeDynamics(self.object, -1, lateralFriction=self.cfg.friction, spinningFriction=0.002,
                         rollingFriction=0.0005 if spec.primitive == ObjectPrimitive.SPHERE else 0.0)
        self.spec = spec
        self.arm.reset(HOME)
        return self.object

    def _mesh_shape(self, mesh):
        """Collision and visual shape of a YCB mesh in its own frame (made on first use)."""
        key = (mesh.name, mesh.scale)
        if key not in self._mesh_shapes:
            from ..everyday import COLLISION_FILE, MESH_FILE, mesh_file

            c, p = self.client, self._p
            frame = dict(meshScale=[mesh.scale] * 3)
            turn = Rotation.from_matrix(mesh.file_rotation).as_quat().tolist()
            col = c.createCollisionShape(p.GEOM_MESH, fileName=str(mesh_file(mesh.name, COLLISION_FILE)),
                                         collisionFramePosition=mesh.file_offset.tolist(),
                                         collisionFrameOrientation=turn, **frame)
            vis = c.createVisualShape(p.GEOM_MESH, fileName=str(mesh_file(mesh.name, MESH_FILE)),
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
        """Height of the object's lowest point above the desk (from its bounding box)."""
        return float(self.client.getAABB(self.object)[0][2])

    def snapshot(self, width: int = 320, height: int = 240, eye=(0.25, -0.45, 0.35), target=(-0.05, 0.0, 0.1)):
        """An RGB picture of the scene (TinyRenderer)."""
        c, p = self.client, self._p
        view = c.computeViewMatrix(list(eye), list(target), [0, 0, 1])
        proj = c.computeProjectionMatrixFOV(55, width / height, 0.05, 5.0)
        _, _, rgba, _, _ = c.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER)
        return np.asarray(rgba, np.uint8).reshape(height, width, 4)[..., :3].copy()


def tool_rotation(approach, closing) -> np.ndarray:
    """Tool frame rotation with x = ``approach`` and y = ``closing`` (made orthogonal)."""
    x = np.asarray(approach, float) / np.linalg.norm(approach)
    y = np.asarray(closing, float) - (np.asarray(closing, float) @ x) * x
    y /= np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


def world_grasps(estimate, T_world_camera: np.ndarray) -> list:
    """The ranked grasps of one object estimate, moved from the camera frame into the world."""
    R, t = T_world_camera[:3, :3], T_world_camera[:3, 3]
    return [dataclasses.replace(g, position=R @ g.position + t, approach=R @ g.approach, closing=R @ g.closing)
            for g in estimate.grasps]


def true_fit(spec: ObjectSpec) -> Fit:
    """The true shape of ``spec`` as a :class:`~repro.fitting.Fit` in the world frame."""
    return Fit(spec.primitive, spec.T_world_object[:3, 3].copy(), spec.T_world_object[:3, :3].copy(),
               np.asarray(spec.extents, float), 0.0)


@dataclasses.dataclass
class Plan:
    """An executable grasp: the chosen candidate and its joint-space motions."""

    grasp: object
    path: np.ndarray            # home -> pre-grasp (joint space)
    approach: np.ndarray        # pre-grasp -> grasp (joint waypoints)
    rotation: np.ndarray
    target: np.ndarray


def plan_grasp(world: World, candidates, fit: Fit, cfg: TrialConfig):
    """The first candidate (in rank order) that is feasible as the module docstring defines it.

    ``fit`` is the object's shape in the world frame (it bounds how deep the hand goes).

    Returns ``(plan or None, reason, tried)``; ``reason`` is the failure category when no
    candidate is feasible.
    """
    arm, limit = world.arm, cfg.opening - cfg.clearance
    fitting = [g for g in candidates if g.width <= limit]
    if not fitting:
        return None, "wider than the opening", 0
    tried = 0
    obstacles = [world.desk, world.object]
    rejected = world.rejections = {}

    def reject(why):
        rejected[why] = rejected.get(why, 0) + 1

    for g in fitting:
        tried += 1
        a = g.approach / np.linalg.norm(g.approach)
        depth = min(arm.insertion(g.width), 0.5 * float(grasp_rules.width_along(fit, a)))
        target = g.position + a * depth
        for sign in (1.0, -1.0):
            R = tool_rotation(a, sign * g.closing)
            pre = target - a * cfg.pregrasp
            q_pre = arm.ik(pre, R, seed=HOME, seeds=IK_SEEDS)
            if q_pre is None:
                reject("pre-grasp out of reach")
                continue
            # straight approach: IK chained along the line, no joint jumps
            qs, q_prev = [], q_pre
            for s in np.linspace(0, 1, 11)[1:]:
                q = arm.ik(pre + s * (target - pre), R, seed=q_prev)
                if q is None or np.abs(q - q_prev).max() > 0.35:
                    qs = None
                    break
                qs.append(q)
                q_prev = q
            if qs is None:
                reject("approach line out of reach")
                continue
            arm.set_kinematic(qs[-1])
            hits_desk = cfg.desk_check and arm.touching(world.desk, margin=0.003)
            arm.set_kinematic(HOME)
            if hits_desk:
                reject("hand on the desk")
                continue
            try:
                path = planning.plan(arm, HOME, q_pre, obstacles, cfg.planner)
            except planning.PlanningError:
                reject("no collision-free path")
                continue
            return Plan(g, path, np.array([q_pre] + qs), R, target), "", tried
    return None, "no reachable grasp", tried


def execute(world: World, plan: Plan, cfg: TrialConfig, frames: list | None = None) -> tuple[str, float, float]:
    """Run a planned grasp under physics. Returns ``(failure or "", lift achieved, simulated seconds)``."""
    arm, c = world.arm, world.client
    steps = 0
    for q in plan.path:                                  # collision-free by construction
        arm.set_kinematic(q)
    arm.reset(plan.approach[0], fingers=0.0)
    if frames is not None:
        frames.append(("pre-grasp", world.snapshot()))
    desk_links = range(2, c.getNumJoints(arm.body))
    collided = False
    for q in plan.approach[1:]:
        arm.hold(q)
        world.step(12)
        steps += 12
        if any(c.getContactPoints(arm.body, world.desk, linkIndexA=link) for link in desk_links):
            collided = True
    world.step(24)
    steps += 24
    if frames is not None:
        frames.append(("approach", world.snapshot()))
    if collided:
        return "desk collision on approach", 0.0, steps * cfg.dt
    arm.set_fingers(arm.cfg.finger_close)
    world.step(240)
    steps += 240
    if frames is not None:
        frames.append(("fingers closed", world.snapshot()))
    if arm.finger_contacts(world.object) == 0:
        return "no finger contact", 0.0, steps * cfg.dt
    p0, R = arm.tool_pose()
    q_prev = arm.q()
    per_waypoint = max(1, int(round(cfg.lift / 30 / cfg.lift_speed / cfg.dt)))
    for s in np.linspace(0, 1, 31)[1:]:
        q = arm.ik(p0 + np.array([0, 0, cfg.lift * s]), R, seed=q_prev, tol=4e-3)
        if q is None:
            break
        arm.hold(q)
        world.step(per_waypoint)
        steps += per_waypoint
        q_prev = q
    if frames is not None:
        frames.append(("lifted", world.snapshot()))
    world.step(int(round(cfg.hold_s / cfg.dt)))
    steps += int(round(cfg.hold_s / cfg.dt))
    if frames is not None:
        frames.append((f"after {cfg.hold_s:g} s", world.snapshot()))
    held = arm.finger_contacts(world.object) > 0 and world.object_bottom() >= cfg.success_height
    return ("" if held else "slip during the lift"), float(world.object_bottom()), steps * cfg.dt


def run_trial(seed: int, primitive, net=None, cfg: TrialConfig = TrialConfig(), world: World | None = None,
              frames: bool = False, spec: ObjectSpec | None = None) -> TrialResult:
    """One seeded grasp trial (see the module docstring). The same seed gives the same outcome.

    Parameters
    ----------
    seed : int
        Scene seed: object size, pose and sensor noise are drawn from it.
    primitive : ObjectPrimitive or str
        What is put on the desk.
    net : ShapeNets3D, optional
        The surface classifier (``perception="network"``; default: the cached chapter-3 model).
    world : World, optional
        Reuse a pybullet world across trials.
    frames : bool
        Keep RGB snapshots of the trial's stages in ``TrialResult.frames``.
    spec : ObjectSpec, optional
        Put this object on the desk instead of drawing one (the seed still draws the noise).
    """
    t0 = time.perf_counter()
    prim = ObjectPrimitive[primitive.upper()] if isinstance(primitive, str) else ObjectPrimitive(primitive)
    rng = np.random.default_rng([int(seed), int(prim)])
    if spec is None:
        spec = sample_object(rng, prim, cfg)
    elif spec.primitive != prim:
        raise ValueError(f"spec is a {spec.primitive.label}, the trial asks for a {prim.label}")
    return _trial(seed, spec, prim.label, rng, net, cfg, world, frames, t0)


MESH_TRIAL_SEED_BASE = 2000
"""Chapter 8's grasp trials of the YCB meshes use seeds 2000, 2001, ..."""


def run_mesh_trial(seed: int, name: str, net=None, cfg: TrialConfig = TrialConfig(), world: World | None = None,
                   frames: bool = False, lying_share: float | None = None) -> TrialResult:
    """One seeded grasp trial of a YCB mesh (chapter 8) instead of a primitive.

    The mesh (real size) rests on the desk with a random yaw, lying on a side with
    probability ``lying_share`` (default: :class:`repro.everyday.EverydayConfig`'s), near
    the origin as in :func:`sample_object`; it settles under physics (1 s), and the scan
    is cast against the visual mesh in its settled pose. The trial then goes on as
    :func:`run_trial`'s. ``primitive`` in the result is the primitive the object is
    scored against, ``"any"`` for the mustard bottle (no primitive is wrong for it, so
    its failures are never "wrong primitive").
    """
    from ..everyday import GRASP_OBJECTS, EverydayConfig, load_mesh, resting_spec, rest_pose

    if cfg.perception != "network":
        raise ValueError("a mesh trial needs perception='network': a mesh has no true primitive to grasp by")
    t0 = time.perf_counter()
    mesh = load_mesh(name)                              # MeshError for an unknown name
    rng = np.random.default_rng([int(seed), 100 + list(GRASP_OBJECTS).index(name)])
    lying = EverydayConfig().lying_share if lying_share is None else float(lying_share)
    spec = resting_spec(mesh, rest_pose(rng, mesh, lying), desk_position(rng, cfg))
    return _trial(seed, spec, mesh.primitive.label if mesh.primitive is not None else "any", rng, net, cfg,
                  world, frames, t0, mesh)


def _trial(seed, spec, truth, rng, net, cfg, world, frames, t0, mesh=None) -> TrialResult:
    """The part of a trial after the object is drawn (see :func:`run_trial`)."""
    from ..pipeline import PipelineConfig, approximate, default_model

    own = world is None
    world = world or World(cfg)
    shots: list | None = [] if frames else None
    try:
        world.place(spec, mesh)
        settle = 60 if mesh is None else 240
        world.step(settle)                               # let the object settle
        if mesh is not None:                             # a mesh may tip or roll a little: scan it as it rests
            spec = dataclasses.replace(spec, T_world_object=world.object_pose())
        T_wc = look_at(cfg.eye, cfg.target)
        predicted, candidates = "", []
        if cfg.perception == "ground_truth":
            fit = true_fit(spec)
            predicted = truth
            candidates = grasp_rules.grasps(fit, np.array([0, 0, 1.0, 0.0]), np.array([cfg.eye], float),
                                            grasp_rules.GraspConfig(max_opening=cfg.opening - cfg.clearance))

        else:
            if mesh is None:
                scan = render_scan(SceneSpec(T_wc, (spec,)), cfg.scene_config(), rng)
            else:
                from ..everyday import EverydayConfig, render_everyday_scan

                scan = render_everyday_scan(SceneSpec(T_wc, (spec,)), [mesh.name],
                                            EverydayConfig(scene=cfg.scene_config()), rng)
            net = net if net is not None else default_model()
            pcfg = PipelineConfig(grasp=grasp_rules.GraspConfig(max_opening=cfg.opening - cfg.clearance))
            try:
                est = approximate(scan, net, pcfg)
                objects = [o for o in est.objects if o.fit is not None]
            except ValueError:
                objects = []
            if objects:
                best = max(objects, key=lambda o: o.points)
                predicted = best.primitive.label
                candidates = world_grasps(best, T_wc)
                R, t = T_wc[:3, :3], T_wc[:3, 3]
                fit = dataclasses.replace(best.fit, center=R @ best.fit.center + t, rotation=R @ best.fit.rotation)
        if shots is not None:
            shots.append(("on the desk", world.snapshot()))
        world.rejections = {}
        if not predicted:
            failure, plan, tried = "no object found", None, 0
        else:
            plan, failure, tried = plan_grasp(world, candidates, fit, cfg)
        lifted, sim_t = 0.0, settle * cfg.dt
        if plan is not None:
            failure, lifted, t_exec = execute(world, plan, cfg, shots)
            sim_t += t_exec
        if failure and predicted and truth != "any" and predicted != truth:
            failure = "wrong primitive"
        g = plan.grasp.to_dict() if plan is not None else None
        return TrialResult(int(seed), truth, not failure, failure, predicted, [float(x) for x in spec.extents],
                           g, float(lifted), float(sim_t), time.perf_counter() - t0, tried,
                           "; ".join(f"{k}: {v}" for k, v in world.rejections.items()), shots or [],
                           mesh.name if mesh is not None else "")
    finally:
        if own:
            world.close()


PAPER_FIG11 = {"hexahedron": 0.933, "cylinder": 0.833, "sphere": 0.800}
"""Figure 11 of the paper: grasp success per object primitive (30 scenes each)."""

PRIMITIVES = ("hexahedron", "cylinder", "sphere")


TRIAL_SEED_BASE = 1000
"""The reported trials use seeds 1000, 1001, ...; seeds below 1000 were used while the
simulation and its settings were developed (chapter 7 says which settings)."""


_WORKER: dict = {}
"""State of a trial worker process: its own pybullet world, the network and the settings."""


def _start_worker(net, cfg: TrialConfig) -> None:
    import torch

    torch.set_num_threads(1)               # one core per worker: the workers share the machine
    _WORKER.update(world=World(cfg), net=net, cfg=cfg)


def _trial_keeping_frames(job, net, cfg: TrialConfig, world: World) -> TrialResult:
    """One job ``(primitive or mesh name, seed, keep)`` of :func:`run_experiment`; snapshots
    kept only for a requested trial or a failure (the only ones the experiment may show)."""
    what, seed, keep = job
    trial = run_trial if what in PRIMITIVES else run_mesh_trial
    r = trial(seed, what, net, cfg, world, frames=True)
    if not (keep or r.failure):
        r.frames = []
    return r


def _worker_trial(job):
    return _trial_keeping_frames(job, _WORKER["net"], _WORKER["cfg"], _WORKER["world"])


def default_workers() -> int:
    """Trial worker processes: one per core, at most 2 (the target machine has 2 cores)."""
    import os

    return max(1, min(2, os.cpu_count() or 1))


def run_experiment(n_per_primitive: int = 30, net=None, cfg: TrialConfig = TrialConfig(), seed0: int = TRIAL_SEED_BASE,
                   progress: bool = True, keep_frames=(), workers: int | None = None, objects=PRIMITIVES) -> tuple:
    """``n_per_primitive`` seeded trials of each primitive; returns ``(trials DataFrame, frames)``.

    ``objects`` names what is grasped: primitives (:func:`run_trial`, default: all three)
    or YCB mesh names (:func:`run_mesh_trial`, chapter 8), ``n_per_primitive`` trials each.
    ``frames`` maps ``(primitive or mesh, seed)`` to the snapshots of the trials named in
    ``keep_frames`` and of the first trial of every failure category.

    ``workers`` (default :func:`default_workers`) processes run the trials side by side,
    each with its own pybullet world. A trial's outcome depends on its seed alone (the
    world is reset for every trial), so the table is the same for any number of workers
    (a test checks it; on the 90 trials of Figure 11 two workers gave the one-worker
    table to the last digit), apart from the measured ``wall_time``.
    """
    import pandas as pd
    from ..progress import bar

    from ..pipeline import default_model

    if cfg.perception == "network" and net is None:
        net = default_model()
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    jobs = [(p, seed0 + i, (p, seed0 + i) in keep_frames) for p in objects for i in range(n_per_primitive)]
    shown = dict(total=len(jobs), desc="grasp trials", enabled=progress, mininterval=5)
    if workers == 1 or len(jobs) < 2:
        with World(cfg) as world:
            results = [_trial_keeping_frames(job, net, cfg, world) for job in bar(jobs, **shown)]
    else:
        import multiprocessing as mp

        # spawn, not fork: torch and pybullet in the parent are not fork-safe
        with mp.get_context("spawn").Pool(min(workers, len(jobs)), _start_worker, (net, cfg)) as pool:
            results = list(bar(pool.imap(_worker_trial, jobs), **shown))
    rows, frames, seen_failures = [], {}, set()
    for (prim, seed, keep), r in zip(jobs, results):
        if keep or (r.failure and r.failure not in seen_failures):
            frames[(prim, seed)] = r.frames
            seen_failures.add(r.failure)
        rows.append(r.row())
    return pd.DataFrame(rows), frames


def fig11_table(trials, paper: dict = PAPER_FIG11):
    """``primitive, trials, successes, rate, ci_low, ci_high, paper_rate`` per primitive (Figure 11)."""
    import pandas as pd

    from ..evaluation import wilson_interval

    rows = []
    for prim in PRIMITIVES:
        t = trials[trials.primitive == prim]
        k, n = int(t.success.sum()), len(t)
        lo, hi = wilson_interval(k, n) if n else (np.nan, np.nan)
        rows.append({"primitive": prim, "trials": n, "successes": k, "rate": k / n if n else np.nan,
                     "ci_low": lo, "ci_high": hi, "paper_rate": paper.get(prim, np.nan)})
    return pd.DataFrame(rows)


def mesh_grasp_table(trials, reference=None):
    """Per YCB mesh (chapter 8): ``mesh, primitive, trials, successes, rate, ci_low,
    ci_high``, how often each object primitive was predicted (``predicted_<name>``, and
    ``predicted_nothing`` when no object was found) and, given ``reference`` (a
    :func:`fig11_table`), ``primitive_rate``: the rate of the primitive the mesh is scored
    against in that table (NaN for the mustard bottle)."""
    import pandas as pd

    from ..evaluation import wilson_interval

    ref = {} if reference is None else dict(zip(reference.primitive, reference.rate))
    rows = []
    for mesh, t in trials.groupby("mesh", sort=False):
        k, n = int(t.success.sum()), len(t)
        lo, hi = wilson_interval(k, n)
        prim = t.primitive.iloc[0]
        rows.append({"mesh": mesh, "primitive": prim, "trials": n, "successes": k, "rate": k / n,
                     "ci_low": lo, "ci_high": hi,
                     **{f"predicted_{p}": int((t.predicted == p).sum()) for p in PRIMITIVES},
                     "predicted_nothing": int((t.predicted == "").sum()),
                     **({"primitive_rate": ref.get(prim, np.nan)} if reference is not None else {})})
    return pd.DataFrame(rows)


def failure_table(trials, by: str = "primitive"):
    """Failed trials counted per category (rows, :data:`FAILURES` order) and primitive
    (columns; ``by="mesh"``: per mesh, in the order the trials ran)."""
    import pandas as pd

    failed = trials[~trials.success.astype(bool)]
    columns = PRIMITIVES if by == "primitive" else list(dict.fromkeys(trials[by]))
    counts = {col: [int(((failed[by] == col) & (failed.failure == f)).sum()) for f in FAILURES]
              for col in columns}
    return pd.DataFrame(counts, index=pd.Index(FAILURES, name="failure"))


def share_that_fits(n: int = 20000, cfg: TrialConfig = TrialConfig(), seed: int = 0) -> dict:
    """Per primitive, the share of the paper's size range whose narrowest rule grasp fits the hand.

    Drawn exactly as :func:`repro.scene.sample_shape` draws the approximation experiment's
    objects; ``fits`` means ``width <= opening - 2 clearance`` as in :func:`sample_object`.
    """
    rng = np.random.default_rng(seed)
    scfg, limit = cfg.scene_config(), cfg.opening - 2 * cfg.clearance
    out = {}
    for prim in PRIMITIVES:
        p = ObjectPrimitive[prim.upper()]
        w = [narrowest_width(p, sample_shape(rng, p, scfg)[0]) for _ in range(n)]
        out[prim] = float(np.mean(np.asarray(w) <= limit))
    return out


def run_setting(setting: str, n_per_primitive: int, net, cfg: TrialConfig, seed0: int = TRIAL_SEED_BASE,
                progress: bool = True):
    """:func:`run_experiment` for one named setting: ``(Figure 11 table with a setting column, trials, frames)``."""
    trials, frames = run_experiment(n_per_primitive, net, cfg, seed0=seed0, progress=progress)
    table = fig11_table(trials)
    table.insert(1, "setting", setting)
    return table, trials, frames


def failure_examples(trials, frames, kinds=None, per_kind: int = 1) -> list:
    """``(title, frames)`` of up to ``per_kind`` failed trials of each failure kind in ``kinds`` (default: all)."""
    out, shown = [], {}
    by = "mesh" if "mesh" in trials else "primitive"
    for (prim, seed), shots in frames.items():
        row = trials[(trials[by] == prim) & (trials.seed == seed)]
        if row.empty or bool(row.success.iloc[0]):
            continue
        r = row.iloc[0]
        if (kinds is None or r.failure in kinds) and shown.get(r.failure, 0) < per_kind:
            shown[r.failure] = shown.get(r.failure, 0) + 1
            what = f"grasp: {r.surface}" if r.surface else f"extents {r.extents} m, not attempted"
            out.append((f"{prim}, seed {seed}: {r.failure} ({what})", shots))
    return out
