"""One grasp trial of the grasping experiment (paper Sec. 4.3, Figures 10 to 12) in pybullet.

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

from .. import grasp as grasp_rules
from ..camera import look_at
from ..fitting import Fit
from ..primitives import ObjectPrimitive
from ..scene import ObjectSpec, SceneError, resting_height, sample_shape
from . import planning
from .robot import HOME, IK_SEEDS
from .settings import FAILURES, TrialConfig  # noqa: F401  (FAILURES: the categories a TrialResult uses)
from .world import MeshObject, PrimitiveObject, World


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

    ``fit`` is the object's shape in the world frame (it bounds how deep the hand goes,
    unless a candidate carries its own ``reach``).

    Returns ``(plan or None, reason, tried)``; ``reason`` is the failure category when no
    candidate is feasible.
    """
    arm, limit = world.arm, cfg.grasp_config().max_opening     # the usable opening the rules used
    fitting = [g for g in candidates if g.width <= limit]
    if not fitting:
        return None, "wider than the opening", 0
    tried = 0
    obstacles = [world.desk, world.object]
    rejected = world.rejections = {}

    def reject(why):
        rejected[why] = rejected.get(why, 0) + 1

    def approach_line(target, R):
        """Joint waypoints pre-grasp -> ``target`` (IK chained along the line), or a rejection reason."""
        pre = target - a * cfg.pregrasp
        q_pre = arm.ik(pre, R, seed=HOME, seeds=IK_SEEDS)
        if q_pre is None:
            return None, None, "pre-grasp out of reach"
        qs, q_prev = [], q_pre
        for s in np.linspace(0, 1, 11)[1:]:
            q = arm.ik(pre + s * (target - pre), R, seed=q_prev)
            if q is None or np.abs(q - q_prev).max() > 0.35:
                return None, None, "approach line out of reach"
            qs.append(q)
            q_prev = q
        return q_pre, qs, ""

    for g in fitting:
        tried += 1
        a = g.approach / np.linalg.norm(g.approach)
        reach = g.reach if g.reach is not None else 0.5 * float(grasp_rules.width_along(fit, a))
        depth = min(arm.insertion(g.width), reach)
        for sign in (1.0, -1.0):
            R = tool_rotation(a, sign * g.closing)
            target = g.position + a * depth
            q_pre, qs, why = approach_line(target, R)
            if qs is not None and cfg.sweep_check:
                # our closing-sweep check: where the closing fingers would reach the desk,
                # grasp that much higher up (once; at most sweep_past_top above the surface
                # grasped, the fingertips reaching down past it), or give the candidate up
                arm.set_kinematic(qs[-1])
                gap = arm.closing_clearance(world.desk) - cfg.sweep_margin
                arm.set_kinematic(HOME)
                if gap < 0:
                    up = -gap / max(abs(float(a[2])), 1e-3)
                    if up > depth + cfg.sweep_past_top:
                        q_pre, qs, why = None, None, "fingers close onto the desk"
                    else:
                        target = g.position + a * (depth - up)
                        q_pre, qs, why = approach_line(target, R)
            if qs is None:
                reject(why)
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
    return _trial(seed, PrimitiveObject(spec), rng, net, cfg, world, frames, t0)


def run_mesh_trial(seed: int, name: str, net=None, cfg: TrialConfig = TrialConfig(), world: World | None = None,
                   frames: bool = False, lying_share: float | None = None) -> TrialResult:
    """One seeded grasp trial of a YCB mesh (chapter 8), or of a user's :class:`~repro.everyday.Mesh`
    (``name`` the mesh itself), instead of a primitive.

    The mesh (real size) rests on the desk with a random yaw, lying on a side with
    probability ``lying_share`` (default: :class:`repro.everyday.EverydayConfig`'s), near
    the origin as in :func:`sample_object`; it settles under physics (1 s), and the scan
    is cast against the visual mesh in its settled pose. The trial then goes on as
    :func:`run_trial`'s. ``primitive`` in the result is the primitive the object is
    scored against, ``"any"`` for the mustard bottle (no primitive is wrong for it, so
    its failures are never "wrong primitive").
    """
    from ..everyday import GRASP_OBJECTS, EverydayConfig, Mesh, load_mesh, resting_spec, rest_pose
    from ..user_mesh import USER_MESH_STREAM

    if cfg.perception != "network":
        raise ValueError("a mesh trial needs perception='network': a mesh has no true primitive to grasp by")
    t0 = time.perf_counter()
    if isinstance(name, Mesh):                          # a user's mesh (repro.user_mesh.load_mesh_file)
        mesh = name
        rng = np.random.default_rng([USER_MESH_STREAM, int(seed)])
    else:
        mesh = load_mesh(name)                          # MeshError for an unknown name
        rng = np.random.default_rng([int(seed), 100 + list(GRASP_OBJECTS).index(name)])
    lying = EverydayConfig().lying_share if lying_share is None else float(lying_share)
    spec = resting_spec(mesh, rest_pose(rng, mesh, lying), desk_position(rng, cfg))
    return _trial(seed, MeshObject(mesh, spec), rng, net, cfg, world, frames, t0)


def _trial(seed, thing, rng, net, cfg, world, frames, t0) -> TrialResult:
    """The part of a trial after the object is drawn (see :func:`run_trial`); ``thing``: a
    :class:`~repro.sim.world.PrimitiveObject` or :class:`~repro.sim.world.MeshObject`."""
    from ..pipeline import PipelineConfig, approximate, default_model

    own = world is None
    world = world or World(cfg)
    shots: list | None = [] if frames else None
    truth = thing.truth
    try:
        world.place(thing)
        world.step(thing.settle_steps)                   # let the object settle
        thing = thing.settled(world)
        spec = thing.spec
        T_wc = look_at(cfg.eye, cfg.target)
        predicted, candidates = "", []
        if cfg.perception == "ground_truth":
            fit = true_fit(spec)
            predicted = truth
            candidates = grasp_rules.grasps(fit, np.array([0, 0, 1.0, 0.0]), np.array([cfg.eye], float),
                                            cfg.grasp_config())

        else:
            scan = thing.scan(T_wc, cfg.scene_config(), rng)
            net = net if net is not None else default_model()
            pcfg = PipelineConfig(grasp=cfg.grasp_config())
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
                shape = best.grasp_fit if best.grasp_fit is not None else best.fit   # what the grasps were made for
                fit = dataclasses.replace(shape, center=R @ shape.center + t, rotation=R @ shape.rotation)
        if shots is not None:
            shots.append(("on the desk", world.snapshot()))
        world.rejections = {}
        if not predicted:
            failure, plan, tried = "no object found", None, 0
        else:
            plan, failure, tried = plan_grasp(world, candidates, fit, cfg)
        lifted, sim_t = 0.0, thing.settle_steps * cfg.dt
        if plan is not None:
            failure, lifted, t_exec = execute(world, plan, cfg, shots)
            sim_t += t_exec
        if failure and predicted and truth != "any" and predicted != truth:
            failure = "wrong primitive"
        g = plan.grasp.to_dict() if plan is not None else None
        return TrialResult(int(seed), truth, not failure, failure, predicted, [float(x) for x in spec.extents],
                           g, float(lifted), float(sim_t), time.perf_counter() - t0, tried,
                           "; ".join(f"{k}: {v}" for k, v in world.rejections.items()), shots or [], thing.name)
    finally:
        if own:
            world.close()
