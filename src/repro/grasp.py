"""Grasp parameters by the paper's rules (Sec. 2.3, Figure 3).

For every approachable surface of a fitted primitive:

* **approach position** — the centroid of the surface (for a curved surface, of the part
  the sensor sees: the point of the surface in the direction of the object's visible
  points);
* **approach direction** — the surface normal there, pointing into the object;
* **roll** (the direction the fingers close along), by the first rule that applies:

  1. the surface is a cylindrical surface: close perpendicular to the cylinder's axis
     (Figure 3 c-1);
  2. the surface touches the desk: close parallel to the desk, so no finger has to go
     under it (c-2);
  3. otherwise: close along the direction of minimum opening width (c-3); where several
     directions tie (a sphere, a square face), the one most parallel to the desk.

The bottom face (on the desk) is not approachable. Each grasp carries the opening width
the hand needs; one wider than the gripper's maximum opening is flagged as infeasible.
Grasps are ranked: feasible first, then by how much the approach comes from above (a
side approach to a low object makes the arm hit the desk, the paper's Figure 12 A/B),
then by width.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .fitting import Fit, cross3, support_frame
from .primitives import ObjectPrimitive, SurfacePrimitive


@dataclasses.dataclass(frozen=True)
class GraspConfig:
    """``max_opening``: the widest opening a grasp may need, metres.

    Default: the JACO2 two-finger hand's 12.0 cm gap between its open finger pads
    (measured in chapter 7), less 5 mm clearance.

    ``box_fallback`` (our addition, off in the paper's method): when no grasp of the fitted
    primitive fits the opening, grasp the object as the hexahedron fitted to the same points
    (:func:`repro.pipeline.approximate` does it), e.g. a bottle whose fitted cylinder is as
    wide as its outline but whose box has a side inside the opening.

    ``lying_from_above`` (our addition, off in the paper's method): approach the curved side
    of a *lying* cylinder straight from above (the radial direction nearest the desk's up)
    instead of from where its visible points are. From the sensor's side the closing line
    tilts towards the desk and the lower finger meets it before the hand closes (chapter 8).
    """

    max_opening: float = 0.115
    box_fallback: bool = False
    lying_from_above: bool = False

    def additions(self) -> list[str]:
        """The names of our additions that are on (empty: the paper's rules).

        Examples
        --------
        >>> GraspConfig(lying_from_above=True).additions()
        ['lying cylinder from above']
        """
        return [name for name, on in (("box fallback", self.box_fallback),
                                      ("lying cylinder from above", self.lying_from_above)) if on]

    def __post_init__(self) -> None:
        if not self.max_opening > 0:
            raise ValueError(f"max_opening must be > 0, got {self.max_opening}")


@dataclasses.dataclass(frozen=True, eq=False)
class Grasp:
    """One grasp candidate (camera frame, metres). ``approach`` points into the object."""

    position: np.ndarray
    approach: np.ndarray
    closing: np.ndarray
    width: float
    rule: str
    surface: str
    feasible: bool
    from_above: float

    def to_dict(self) -> dict:
        """JSON-friendly form (an entry of ``grasps`` in ``repro approximate``)."""
        return {"position": [float(x) for x in self.position], "approach": [float(x) for x in self.approach],
                "closing": [float(x) for x in self.closing], "width": float(self.width), "rule": self.rule,
                "surface": self.surface, "feasible": bool(self.feasible), "from_above": float(self.from_above)}


@dataclasses.dataclass(frozen=True)
class Surface:
    """An approachable surface of a fitted primitive."""

    name: str
    kind: SurfacePrimitive
    centroid: np.ndarray
    normal: np.ndarray            # outward
    touches_desk: bool


def _unit(v):
    v = np.asarray(v, float)
    n = np.linalg.norm(v)
    return v / n if n > 1e-12 else v


def width_along(fit: Fit, d: np.ndarray):
    """Extent of the fitted shape along direction(s) ``d`` (the opening a hand closing along ``d`` needs).

    ``d`` is one direction (3,) or several (K, 3); returns a float or a (K,) array.
    """
    d = np.asarray(d, float)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    if fit.primitive == ObjectPrimitive.SPHERE:
        w = np.full(d.shape[:-1], float(fit.extents[0]))
    elif fit.primitive == ObjectPrimitive.CYLINDER:
        c = np.abs(d @ fit.rotation[:, 2])
        w = c * fit.extents[2] + np.sqrt(np.clip(1 - c * c, 0, None)) * fit.extents[0]
    else:
        w = np.abs(d @ fit.rotation) @ fit.extents
    return float(w) if w.ndim == 0 else w


def surfaces(fit: Fit, plane: np.ndarray, points: np.ndarray | None = None,
             lying_from_above: bool = False) -> list[Surface]:
    """The approachable surfaces of ``fit`` resting on ``plane`` (the bottom is left out).

    ``lying_from_above``: see :class:`GraspConfig`.
    """
    up = support_frame(plane)[2]
    c, R, e = fit.center, fit.rotation, fit.extents
    seen = _unit(np.nanmean(points, axis=0) - c) if points is not None and len(points) else _unit(-c)
    out = []
    if fit.primitive == ObjectPrimitive.HEXAHEDRON:
        for i, name in ((0, "x"), (1, "y"), (2, "z")):
            for sign in (1, -1):
                n = sign * R[:, i]
                if n @ up < -0.9:
                    continue                                   # the bottom face
                out.append(Surface(f"{'+' if sign > 0 else '-'}{name} face", SurfacePrimitive.RECTANGLE,
                                   c + n * e[i] / 2, n, touches_desk=abs(n @ up) < 0.5))
    elif fit.primitive == ObjectPrimitive.CYLINDER:
        a = R[:, 2]
        r, half = e[0] / 2, e[2] / 2
        standing = abs(a @ up) > 0.5
        towards = up if lying_from_above and not standing else seen
        radial = _unit(towards - (towards @ a) * a)
        out.append(Surface("side", SurfacePrimitive.CYLINDRICAL_SURFACE, c + radial * r, radial,
                           touches_desk=standing))
        for sign, name in ((1, "top disk" if standing else "+end disk"), (-1, "bottom disk" if standing else "-end disk")):
            n = sign * a
            if n @ up < -0.9:
                continue
            out.append(Surface(name, SurfacePrimitive.DISK, c + n * half, n, touches_desk=not standing))
    else:
        r = e[0] / 2
        out.append(Surface("cap", SurfacePrimitive.SPHERICAL_CAP, c + seen * r, seen, touches_desk=False))
    return out


ROLL_RULE_NAMES = {"cylindrical surface": "c-1", "touches the desk": "c-2", "free surface": "c-3"}
"""The paper's name (Figure 3) of each roll rule, by the start of a grasp's ``rule`` text."""


def rule_name(rule: str) -> str:
    """The paper's short name of a grasp's roll rule, e.g. ``"c-2 (touches the desk)"``.

    Examples
    --------
    >>> rule_name("touches the desk: close parallel to the desk")
    'c-2 (touches the desk)'
    """
    head = rule.split(":")[0]
    return f"{ROLL_RULE_NAMES[head]} ({head})" if head in ROLL_RULE_NAMES else rule


def grasp_for(surface: Surface, fit: Fit, plane: np.ndarray, cfg: GraspConfig = GraspConfig(), frame=None) -> Grasp:
    """Apply the roll rules of Figure 3 to one surface (``frame``: ``support_frame(plane)``, if known)."""
    frame = support_frame(plane) if frame is None else frame
    up = frame[2]
    approach = -_unit(surface.normal)
    if surface.kind == SurfacePrimitive.CYLINDRICAL_SURFACE:
        closing = _unit(cross3(fit.rotation[:, 2], approach))
        rule = "cylindrical surface: close perpendicular to the axis"
    elif surface.touches_desk:
        closing = cross3(approach, up)
        if np.linalg.norm(closing) < 1e-6:
            closing = frame[0]
        closing = _unit(closing)
        rule = "touches the desk: close parallel to the desk"
    else:
        # minimum opening width among directions perpendicular to the approach (1 degree steps,
        # plus the shape's own axes so that a box's edge is hit exactly)
        b1 = _unit(cross3(approach, up if abs(approach @ up) < 0.99 else frame[0]))
        b2 = cross3(approach, b1)
        ang = np.linspace(0, np.pi, 180, endpoint=False)[:, None]
        dirs = np.cos(ang) * b1 + np.sin(ang) * b2
        axes = fit.rotation.T - (fit.rotation.T @ approach)[:, None] * approach
        axes = axes[np.linalg.norm(axes, axis=1) > 0.5]
        dirs = np.vstack([axes, dirs]) if len(axes) else dirs
        w = width_along(fit, dirs)
        # ties (a sphere: every direction; a square face: two) go to the direction most
        # parallel to the desk, so that neither finger has to reach down towards it
        ties = np.flatnonzero(w <= w.min() + 1e-3)
        closing = _unit(dirs[ties[int(np.argmin(np.abs(dirs[ties] @ up)))]])
        rule = "free surface: close along the minimum opening width"
    width = width_along(fit, closing)
    return Grasp(surface.centroid, approach, closing, width, rule, surface.name,
                 feasible=width <= cfg.max_opening, from_above=float(-approach @ up))


def grasps(fit: Fit, plane: np.ndarray, points: np.ndarray | None = None, cfg: GraspConfig = GraspConfig()) -> list[Grasp]:
    """All grasp candidates of a fitted object, best first (feasible, from above, narrow).

    Examples
    --------
    >>> import numpy as np
    >>> from repro.fitting import Fit
    >>> from repro.primitives import ObjectPrimitive
    >>> box = Fit(ObjectPrimitive.HEXAHEDRON, np.array([0, 0, 1.0]), np.diag([1.0, -1.0, -1.0]),
    ...           np.array([0.2, 0.1, 0.05]), 0.0)
    >>> best = grasps(box, np.array([0, 0, -1.0, 1.025]))[0]     # desk at z = 1.025, camera above
    >>> best.surface, round(best.width, 3), (best.approach.round(3) + 0.0).tolist()
    ('+z face', 0.1, [0.0, 0.0, 1.0])
    """
    frame = support_frame(plane)
    cands = [grasp_for(s, fit, plane, cfg, frame) for s in surfaces(fit, plane, points, cfg.lying_from_above)]
    return sorted(cands, key=lambda g: (not g.feasible, -round(g.from_above, 6), g.width))
