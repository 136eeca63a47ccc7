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

from .fitting import Fit, FitError, _from_support, _min_area_rect, _to_support, cross3, support_frame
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

    ``points_fallback`` (our addition, off in the paper's method): after the grasps of the
    fitted primitive, offer the hand more candidates, tried only where none before them can
    be executed: those of the hexahedron fitted to the same points, then grasps from above
    across the narrowest slabs of the object's own points (:func:`slab_grasps`), e.g. the
    grip of a power drill lying on its side, whose primitive and box are both wider than
    the hand (:func:`repro.pipeline.approximate` appends them; chapter 8).
    """

    max_opening: float = 0.115
    box_fallback: bool = False
    lying_from_above: bool = False
    points_fallback: bool = False

    def additions(self) -> list[str]:
        """The names of our additions that are on (empty: the paper's rules).

        Examples
        --------
        >>> GraspConfig(lying_from_above=True).additions()
        ['lying cylinder from above']
        """
        return [name for name, on in (("box fallback", self.box_fallback),
                                      ("lying cylinder from above", self.lying_from_above),
                                      ("grasps from the points", self.points_fallback)) if on]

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
    reach: float | None = None
    """How far past ``position`` along the approach the hand may go (half the shape's extent
    along it), where the grasp was not made for the object's fitted shape (the
    ``points_fallback`` candidates); None: half the fitted shape's extent, as the paper's rules."""

    def to_dict(self) -> dict:
        """JSON-friendly form (an entry of ``grasps`` in ``repro approximate``)."""
        return {"position": [float(x) for x in self.position], "approach": [float(x) for x in self.approach],
                "closing": [float(x) for x in self.closing], "width": float(self.width), "rule": self.rule,
                "surface": self.surface, "feasible": bool(self.feasible), "from_above": float(self.from_above),
                **({"reach": float(self.reach)} if self.reach is not None else {})}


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


def _mean_point(points: np.ndarray) -> np.ndarray:
    """``np.nanmean(points, axis=0)``, without its cost (~0.2 ms) where every point is finite, as
    an object's points are: on finite input the two sum alike and so agree bit for bit."""
    points = np.asarray(points, float)
    return points.mean(0) if np.isfinite(points).all() else np.nanmean(points, axis=0)


def surfaces(fit: Fit, plane: np.ndarray, points: np.ndarray | None = None,
             lying_from_above: bool = False) -> list[Surface]:
    """The approachable surfaces of ``fit`` resting on ``plane`` (the bottom is left out).

    ``lying_from_above``: see :class:`GraspConfig`.
    """
    up = support_frame(plane)[2]
    c, R, e = fit.center, fit.rotation, fit.extents
    seen = _unit(_mean_point(points) - c) if points is not None and len(points) else _unit(-c)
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


SLAB_RULE = "points: close across the narrowest slab of the object's points"
"""The ``rule`` of a :func:`slab_grasps` candidate."""


def slab_grasps(points: np.ndarray, plane: np.ndarray, cfg: GraspConfig = GraspConfig(), thickness: float = 0.03,
                step: float = 0.01, directions: int = 36, keep: int = 3, min_points: int = 20,
                square: float = 0.006) -> list[Grasp]:
    """Grasps from straight above across narrow slabs of an object's own points (our addition).

    For each of ``directions`` closing directions parallel to the desk (evenly spread,
    starting from an edge of the footprint's minimum-area rectangle, so that a box-like
    part is cut square whichever way the object lies), the object's points
    are cut into slabs ``thickness`` thick across it (the fingers' pads), centred every
    ``step`` metres; a slab whose points span no more than ``cfg.max_opening`` along the
    closing direction can be gripped from above between the two fingers, which come down
    outside its points, where both its ends are faces square to the closing direction: the
    points of the slab's two outer quarters end within ``square`` metres of each other at
    either side (so that the pads press on faces, not on a corner or on faces that slant
    across them and squeeze the object out). A slab is scored by its distance from the object's centre in plan
    (the torque in the lift) plus its width (a cut square to a bar is its narrowest, and
    the pads meet its faces squarely); of each direction the best slab is kept, and the
    ``keep`` best of those are returned, best first. A slab needs ``min_points`` points.

    The grasp is at the top of the slab's points, its ``reach`` half their height above
    the desk (the paper's grip-depth rule, half the extent along the approach).

    Examples
    --------
    A T of a 4 cm grip under an 18 cm bar, 5 cm tall, on a desk at z = 0 seen from above:

    >>> import numpy as np
    >>> g = np.mgrid[-0.09:0.09:0.005, 0.0:0.05:0.005].reshape(2, -1).T        # the bar
    >>> h = np.mgrid[-0.02:0.02:0.005, -0.12:0.0:0.005].reshape(2, -1).T       # the grip
    >>> xy = np.vstack([g, h])
    >>> pts = np.column_stack([xy, np.full(len(xy), 0.05)])
    >>> best = slab_grasps(pts, np.array([0, 0, 1.0, 0.0]))[0]
    >>> round(best.width, 3), np.abs(best.closing.round(3)).tolist(), best.reach
    (0.035, [1.0, 0.0, 0.0], 0.025)
    """
    pts = np.asarray(points, float)
    pts = pts[np.isfinite(pts).all(1)]
    if len(pts) < min_points:
        return []
    F, q = _to_support(pts, plane)
    centre = q[:, :2].mean(0)
    try:
        a0 = _min_area_rect(q[:, :2])[1]
    except FitError:                                    # all points on a line: any start will do
        a0 = 0.0
    best = []
    for ang in a0 + np.linspace(0, np.pi, int(directions), endpoint=False):
        d = np.array([np.cos(ang), np.sin(ang)])
        e = np.array([-d[1], d[0]])
        s, t = (q[:, :2] - centre) @ d, (q[:, :2] - centre) @ e
        found = None
        for tc in np.arange(np.floor(t.min() / step) * step, t.max() + step / 2, step):
            inside = np.abs(t - tc) <= thickness / 2
            if inside.sum() < min_points:
                continue
            lo, hi = s[inside].min(), s[inside].max()
            if hi - lo > cfg.max_opening:
                continue                       # wider than the hand
            ends = []
            for side in (-1, 1):               # the slab's two outer quarters: where the pads' edges press
                quarter = inside & (side * (t - tc) >= thickness / 4)
                if quarter.sum() >= 3:
                    ends.append((s[quarter].min(), s[quarter].max()))
            if len(ends) < 2 or max(abs(ends[0][0] - ends[1][0]), abs(ends[0][1] - ends[1][1])) > square:
                continue                       # an end slants across the pads: a corner, or a cut across a bar
            score = float(np.hypot((lo + hi) / 2, tc)) + (hi - lo)
            if found is None or score < found[0]:
                found = (score, hi - lo, (lo + hi) / 2, tc, float(q[inside, 2].max()), d, e)
        if found is not None:
            best.append(found)
    out = []
    for _, width, sc, tc, top, d, e in sorted(best, key=lambda b: (round(b[0], 6), b[1]))[:keep]:
        xy = centre + sc * d + tc * e
        position = _from_support(F, plane, [xy[0], xy[1], top])
        closing = _unit(d[0] * F[0] + d[1] * F[1])
        out.append(Grasp(position, -F[2], closing, float(width), SLAB_RULE, "slab", feasible=True,
                         from_above=1.0, reach=0.5 * top))
    return out


def fallback_grasps(box: Fit | None, points: np.ndarray, plane: np.ndarray, cfg: GraspConfig = GraspConfig()) -> list[Grasp]:
    """The extra candidates of ``cfg.points_fallback``: the grasps of ``box`` (the hexahedron
    fitted to the object's points; None: none), each with its ``reach``, then :func:`slab_grasps`."""
    boxed = []
    if box is not None:
        boxed = [dataclasses.replace(g, reach=0.5 * float(width_along(box, g.approach)))
                 for g in grasps(box, plane, points, cfg)]
    return boxed + slab_grasps(points, plane, cfg)
