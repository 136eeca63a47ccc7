"""Collision-free joint-space paths with OMPL's RRTConnect (the planner MoveIt uses by default).

The state space is the arm's six joint angles within their limits (the continuous
joints 1, 4 and 6 are bounded to the URDF's +-2 pi). A state is valid when no arm link
past the mounting comes within ``clearance`` of the desk or of any obstacle body; pybullet
answers that with ``getClosestPoints`` after the arm is put there kinematically. OMPL
checks motions at ``resolution`` (a fraction of the space's extent), shortcuts the path
and we interpolate it for execution.
"""

from __future__ import annotations

import dataclasses

import numpy as np


class PlanningError(RuntimeError):
    """No collision-free path was found in the time given (or start/goal are in collision)."""


@dataclasses.dataclass(frozen=True)
class PlannerConfig:
    """RRTConnect settings; ``seed`` makes OMPL's sampling repeatable."""

    time_limit: float = 2.0
    clearance: float = 0.005
    resolution: float = 0.005
    waypoints: int = 40
    seed: int = 1


def _ompl(seed: int = 1):
    """OMPL's modules, quiet, with its seed generator set to ``seed`` again.

    OMPL gives every random generator it creates (a planner's sampler, the path
    simplifier's) the next seed of one process-wide sequence. Seeded once per process,
    a plan would depend on how many plans that process had made before, so a trial's
    outcome on which worker ran it and after which trials. :func:`plan` creates all its
    OMPL objects after this call, so each plan depends on its inputs alone. (OMPL logs an
    error when the sequence is set again after use; it is muted for that call.)
    """
    from ompl import base as ob, geometric as og, util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed))
    ou.setLogLevel(ou.LOG_WARN)
    return ob, og, ou


def state_valid(arm, q, obstacles, clearance: float) -> bool:
    """Whether the arm at ``q`` keeps ``clearance`` from every body in ``obstacles``."""
    arm.set_kinematic(q)
    return not any(arm.touching(b, margin=clearance) for b in obstacles)


def plan(arm, q_start, q_goal, obstacles, cfg: PlannerConfig = PlannerConfig()) -> np.ndarray:
    """A collision-free joint path from ``q_start`` to ``q_goal``: ``(K, 6)`` array, ends included.

    Raises
    ------
    PlanningError
        When start or goal is in collision or RRTConnect finds nothing in ``time_limit``.
    """
    ob, og, ou = _ompl(cfg.seed)
    q_start, q_goal = np.asarray(q_start, float), np.asarray(q_goal, float)
    saved = arm.q()
    try:
        for name, q in (("start", q_start), ("goal", q_goal)):
            if not state_valid(arm, q, obstacles, cfg.clearance):
                raise PlanningError(f"the {name} configuration is in collision")
        n = len(q_start)
        space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        for i in range(n):
            bounds.setLow(i, float(arm.lower[i]))
            bounds.setHigh(i, float(arm.upper[i]))
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)

        def valid(s) -> bool:
            return state_valid(arm, [s[i] for i in range(n)], obstacles, cfg.clearance)

        si.setStateValidityChecker(valid)
        si.setStateValidityCheckingResolution(cfg.resolution)
        si.setup()
        start, goal = space.allocState(), space.allocState()
        for i in range(n):
            start[i], goal[i] = float(q_start[i]), float(q_goal[i])
        pdef = ob.ProblemDefinition(si)
        pdef.setStartAndGoalStates(start, goal)
        planner = og.RRTConnect(si)
        planner.setProblemDefinition(pdef)
        planner.setup()
        status = planner.solve(cfg.time_limit)
        if not pdef.hasExactSolution():
            raise PlanningError(f"RRTConnect found no collision-free path in {cfg.time_limit} s ({status})")
        path = pdef.getSolutionPath()
        simplifier = og.PathSimplifier(si)
        simplifier.simplifyMax(path)
        states = path.getStates()
        knots = np.array([[s[i] for i in range(n)] for s in states])
    finally:
        arm.set_kinematic(saved)
    return densify(knots, cfg.waypoints)


def densify(knots: np.ndarray, n: int) -> np.ndarray:
    """Resample a piecewise-linear joint path to about ``n`` evenly spaced waypoints (ends kept).

    Examples
    --------
    >>> densify(np.array([[0.0, 0.0], [1.0, 0.0]]), 3).tolist()
    [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]]
    """
    knots = np.asarray(knots, float)
    seg = np.linalg.norm(np.diff(knots, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= 0:
        return knots[[0, -1]]
    t = np.linspace(0.0, s[-1], max(2, n))
    return np.stack([np.interp(t, s, knots[:, i]) for i in range(knots.shape[1])], axis=1)


def path_length(path: np.ndarray) -> float:
    """Joint-space length of a path (radians)."""
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0


__all__ = ["PlannerConfig", "PlanningError", "plan", "densify", "path_length", "state_valid"]
