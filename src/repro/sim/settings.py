"""Settings of the grasping experiment (chapter 7): the trial set-up, the sensor, the failure categories."""

from __future__ import annotations

import dataclasses

from ..camera import SR300, KinectV2Noise
from ..grasp import GraspConfig
from ..paper import SIZE_RANGE_M
from ..scene import SceneConfig
from . import planning
from .robot import ArmConfig

PRIMITIVES = ("hexahedron", "cylinder", "sphere")
"""The object primitives, in the order of the paper's Figure 11."""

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
        Lift height (paper: not given; we lift 15 cm).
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
    box_fallback : bool
        Where no grasp of the fitted primitive fits the hand, grasp the box fitted to the
        object's points (our addition, :class:`repro.grasp.GraspConfig`; chapter 8).
    sweep_check : bool
        Close the fingers kinematically at the grasp pose first; where they would come
        nearer the desk than ``sweep_margin``, grasp that much higher up (our addition,
        chapter 8: low objects, whose fingertips met the desk while closing).
    sweep_margin : float
        Clearance the closing fingers keep from the desk (metres).
    sweep_past_top : float
        How far above the surface it grasps the sweep check may raise a grasp (metres):
        the long fingertips still reach down past the top of a low object. Chosen on a low
        bent bar, one of :data:`repro.user_mesh.DEVELOPMENT_MESHES` (chapter 8's
        development table); 0 gives the check as first chosen.
    lying_from_above : bool
        Approach the curved side of a lying cylinder straight from above (our addition,
        :class:`repro.grasp.GraspConfig`; chapter 8).
    points_fallback : bool
        Where no grasp before them can be executed, try the box's grasps and then grasps
        from above across narrow slabs of the object's points (our addition,
        :class:`repro.grasp.GraspConfig`; chapter 8).
    """

    size_min: tuple = SIZE_RANGE_M[0]
    size_max: tuple = SIZE_RANGE_M[1]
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
    box_fallback: bool = False
    sweep_check: bool = False
    sweep_margin: float = 0.003
    sweep_past_top: float = 0.01
    lying_from_above: bool = False
    points_fallback: bool = False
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

    def grasp_config(self) -> GraspConfig:
        """The grasp rules of a trial: the hand's usable opening (``opening - clearance``) and
        the additions of ours that act on the rules (box fallback, lying cylinders from above,
        grasps from the points)."""
        return GraspConfig(max_opening=self.opening - self.clearance, box_fallback=self.box_fallback,
                           lying_from_above=self.lying_from_above, points_fallback=self.points_fallback)

    def additions(self) -> list[str]:
        """The names of our additions that are on: those of :meth:`grasp_config`, then the sweep check.

        Examples
        --------
        >>> TrialConfig(sweep_check=True, box_fallback=True).additions()
        ['box fallback', 'sweep check']
        """
        return self.grasp_config().additions() + (["sweep check"] if self.sweep_check else [])
