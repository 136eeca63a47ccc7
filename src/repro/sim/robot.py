"""The Kinova JACO2 arm (j2s6s200, two fingers) in pybullet.

The model is the one shipped by the PyPI package ``example-robot-data``
(``robots/kinova_description/robots/kinova.urdf``, from Kinova's ``kinova-ros``). Two
changes are made when it is loaded, in a copy of the file and nowhere else:

* ``package://example-robot-data/`` mesh paths are resolved to the installed package;
* the four finger joints, ``fixed`` in the file, become revolute joints with the limits
  the file already gives them (proximal 0 to 1.51 rad, tip 0 to 2 rad), so the hand can
  close.

Frames: the tool frame is the URDF's ``j2s6s200_end_effector`` link. Its x axis points
out of the palm (the approach direction), its y axis runs from one finger to the other
(the closing direction), and its origin lies 1-2 cm beyond the finger pads.
:func:`measure_opening` measures the gap between the two finger pads.
"""

from __future__ import annotations

import dataclasses
import functools
import site
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..cache import write_atomic
from ..io import quiet_c_output
from ..paths import build_dir

ARM_JOINTS = (1, 2, 3, 4, 5, 6)
"""pybullet joint indices of the six arm joints (``j2s6s200_joint_1`` ... ``_6``)."""
FINGER_JOINTS = (8, 10)
"""Proximal finger joints (0 = open, 1.51 rad = closed)."""
TIP_JOINTS = (9, 11)
"""Distal (tip) finger joints (0 to 2 rad)."""
FINGER_LINKS = (8, 9, 10, 11)
TOOL_LINK = 7
"""The ``j2s6s200_end_effector`` link: the tool frame."""
HOME = (0.0, 2.9, 1.3, -2.07, 1.4, 0.0)
"""A folded arm pose, clear of the desk and out of the camera's view (radians)."""
IK_SEEDS = (
    (-1.65, 3.80, 1.59, -3.14, 2.21, -3.22),    # hand pointing down over the desk
    (-1.74, 4.49, 0.81, -0.19, 1.04, -0.10),    # hand level, pointing away from the base
    (-1.74, 4.49, 0.81, -3.33, 5.24, 3.04),     # the same with the wrist turned over
    (-1.43, 3.74, 0.86, -5.58, 2.46, -1.79),    # oblique, from above and behind
    (-1.20, 2.84, 0.56, -4.53, 2.55, -2.81),
)
"""Extra starting poses for inverse kinematics (found once by random restarts on this model)."""


class RobotModelError(RuntimeError):
    """The JACO2 model cannot be found or loaded (is ``example-robot-data`` installed?)."""


def model_root() -> Path:
    """The ``share/example-robot-data`` folder of the installed ``example-robot-data`` package."""
    import sysconfig

    dirs = [sysconfig.get_paths()["purelib"], *site.getsitepackages()]
    candidates = [Path(d) / "cmeel.prefix" / "share" / "example-robot-data" for d in dirs]
    for c in candidates:
        if (c / "robots" / "kinova_description" / "robots" / "kinova.urdf").is_file():
            return c
    raise RobotModelError("the JACO2 model (robots/kinova_description/robots/kinova.urdf) was not found; "
                          "install the PyPI package example-robot-data (it is pinned in environment.txt)")


def patch_urdf(text: str, root: Path) -> str:
    """Resolve ``package://`` mesh paths under ``root`` and make the four finger joints revolute.

    Examples
    --------
    >>> t = '<joint name="j2s6s200_joint_finger_1" type="fixed"><mesh filename="package://example-robot-data/m.dae"/>'
    >>> patch_urdf(t, Path("/x"))
    '<joint name="j2s6s200_joint_finger_1" type="revolute"><mesh filename="/x/m.dae"/>'
    """
    text = text.replace("package://example-robot-data/", f"{Path(root).as_posix()}/")
    for j in ("finger_1", "finger_2", "finger_tip_1", "finger_tip_2"):
        fixed = f'<joint name="j2s6s200_joint_{j}" type="fixed">'
        if fixed in text:
            text = text.replace(fixed, f'<joint name="j2s6s200_joint_{j}" type="revolute">')
    return text


@functools.lru_cache(maxsize=1)
def jaco_urdf() -> Path:
    """Path of the patched copy of the JACO2 URDF (written once into the build folder)."""
    root = model_root()
    text = patch_urdf((root / "robots" / "kinova_description" / "robots" / "kinova.urdf").read_text(), root)
    out = build_dir() / "robots" / "jaco2_actuated_fingers.urdf"
    if not out.is_file() or out.read_text() != text:
        write_atomic(out, lambda tmp: Path(tmp).write_text(text))
    return out


@dataclasses.dataclass(frozen=True)
class ArmConfig:
    """Where the arm stands and how its motors are driven.

    ``base_position`` is on the desk (world frame, metres; the desk top is ``z = 0``).
    ``finger_force`` bounds the torque of each proximal finger motor (N m, the URDF's
    effort limit is 2), ``finger_close`` is the proximal target when closing (rad).
    """

    base_position: tuple = (-0.50, 0.0, 0.0)
    base_yaw: float = 0.0
    finger_force: float = 1.5
    finger_close: float = 1.3
    tip_ratio: float = 1.0
    arm_force_scale: float = 1.0
    finger_friction: float = 1.2


class Jaco2:
    """One JACO2 arm in a pybullet client (the client is passed in, never the default one).

    Parameters
    ----------
    client : pybullet_utils.bullet_client.BulletClient
    cfg : ArmConfig
    """

    def __init__(self, client, cfg: ArmConfig = ArmConfig()) -> None:
        self.client, self.cfg = client, cfg
        import pybullet as p

        self._p = p
        quat = Rotation.from_euler("z", cfg.base_yaw).as_quat().tolist()
        try:
            with quiet_c_output():
                self.body = client.loadURDF(str(jaco_urdf()), basePosition=list(cfg.base_position),
                                            baseOrientation=quat, useFixedBase=True,
                                            flags=p.URDF_USE_INERTIA_FROM_FILE)
        except Exception as e:                      # pybullet raises a bare error
            raise RobotModelError(f"pybullet could not load the JACO2 model {jaco_urdf()}: {e}") from e
        info = [client.getJointInfo(self.body, j) for j in range(client.getNumJoints(self.body))]
        self.lower = np.array([info[j][8] for j in ARM_JOINTS])
        self.upper = np.array([info[j][9] for j in ARM_JOINTS])
        self.effort = np.array([info[j][10] for j in ARM_JOINTS])
        self.movable = [j for j in range(len(info)) if info[j][2] != p.JOINT_FIXED]
        for link in FINGER_LINKS:
            client.changeDynamics(self.body, link, lateralFriction=cfg.finger_friction)
        self.reset(HOME)

    # --- state -----------------------------------------------------------------------
    def reset(self, q, fingers: float = 0.0) -> None:
        """Put the arm at joint angles ``q`` (and the fingers at ``fingers``), motors holding there."""
        c = self.client
        for j, v in zip(ARM_JOINTS, q):
            c.resetJointState(self.body, j, float(v))
        for j in FINGER_JOINTS:
            c.resetJointState(self.body, j, fingers)
        for j in TIP_JOINTS:
            c.resetJointState(self.body, j, fingers * self.cfg.tip_ratio)
        self.hold(q)
        self.set_fingers(fingers)

    def q(self) -> np.ndarray:
        """Current arm joint angles (6,)."""
        return np.array([s[0] for s in self.client.getJointStates(self.body, ARM_JOINTS)])

    def set_kinematic(self, q) -> None:
        """Move the arm to ``q`` without physics (planning, collision checks)."""
        reset = self.client.resetJointState       # looked up once: each lookup costs a wrapper call
        for j, v in zip(ARM_JOINTS, q):
            reset(self.body, j, float(v))

    def hold(self, q) -> None:
        """Position-control the arm joints towards ``q``."""
        self.client.setJointMotorControlArray(
            self.body, list(ARM_JOINTS), self._p.POSITION_CONTROL, targetPositions=[float(v) for v in q],
            forces=(self.effort * self.cfg.arm_force_scale).tolist(), positionGains=[0.3] * 6)

    def set_fingers(self, angle: float, force: float | None = None) -> None:
        """Drive the proximal fingers to ``angle`` (tips follow at ``tip_ratio``) with bounded torque."""
        f = self.cfg.finger_force if force is None else force
        c, p = self.client, self._p
        c.setJointMotorControlArray(self.body, list(FINGER_JOINTS), p.POSITION_CONTROL,
                                    targetPositions=[angle] * 2, forces=[f] * 2, positionGains=[0.1] * 2)
        c.setJointMotorControlArray(self.body, list(TIP_JOINTS), p.POSITION_CONTROL,
                                    targetPositions=[angle * self.cfg.tip_ratio] * 2, forces=[f / 2] * 2,
                                    positionGains=[0.1] * 2)

    def finger_angles(self) -> np.ndarray:
        """Proximal finger angles (2,)."""
        return np.array([s[0] for s in self.client.getJointStates(self.body, FINGER_JOINTS)])

    # --- kinematics --------------------------------------------------------------------
    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Tool frame in the world: position (3,) and rotation (3, 3) (columns: approach, closing, x cross y)."""
        s = self.client.getLinkState(self.body, TOOL_LINK, computeForwardKinematics=True)
        return np.array(s[4]), np.array(self.client.getMatrixFromQuaternion(s[5])).reshape(3, 3)

    def jacobian(self) -> np.ndarray:
        """The tool frame's 6 x 6 geometric Jacobian (linear rows first) at the current pose."""
        states = self.client.getJointStates(self.body, self.movable)
        q_all = [s[0] for s in states]
        zero = [0.0] * len(q_all)
        lin, ang = self.client.calculateJacobian(self.body, TOOL_LINK, [0.0, 0.0, 0.0], q_all, zero, zero)
        return np.vstack([np.asarray(lin)[:, :6], np.asarray(ang)[:, :6]])

    def ik(self, position, rotation, seed=None, iterations: int = 150, tol: float = 2e-3, seeds=()):
        """Joint angles putting the tool frame at ``position`` / ``rotation`` within the joint limits, or ``None``.

        Damped least squares on pybullet's Jacobian, clipped to the joint limits at every
        step (pybullet's own solver ignores the JACO2's wrist limits), started from
        ``seed`` (the current pose by default) and then from each of ``seeds``. A solution
        must put the tool within ``tol`` metres and 1 degree of the target.
        """
        target_p = np.asarray(position, float)
        target_R = np.asarray(rotation, float)
        saved = self.q()
        starts = [np.asarray(saved if seed is None else seed, float)] + [np.asarray(s, float) for s in seeds]
        try:
            for q in starts:
                q = np.clip(q, self.lower, self.upper)
                for _ in range(iterations):
                    self.set_kinematic(q)
                    p_now, R_now = self.tool_pose()
                    e_p = target_p - p_now
                    e_r = Rotation.from_matrix(target_R @ R_now.T).as_rotvec()
                    if np.linalg.norm(e_p) < tol and np.linalg.norm(e_r) < np.radians(1.0):
                        return q
                    e = np.concatenate([e_p, 0.3 * e_r])
                    J = self.jacobian()
                    J[3:] *= 0.3
                    dq = J.T @ np.linalg.solve(J @ J.T + 1e-3 * np.eye(6), e)
                    step = np.abs(dq).max()
                    if step > 0.2:
                        dq *= 0.2 / step
                    q = np.clip(q + dq, self.lower, self.upper)
        finally:
            self.set_kinematic(saved)
        return None

    def gap_profile(self, depths=np.arange(0.0, -0.0601, -0.005)) -> tuple[np.ndarray, np.ndarray]:
        """Gap between the open fingers at points ``depths`` along the tool's x axis (metres).

        Rays are cast from the tool axis outwards along the closing direction, both ways;
        the gap is the distance between the two finger surfaces they hit. The open hand is
        a V: wide at the tips, narrowing towards the palm, so an object of width ``w``
        enters the hand only as far as the gap allows (:meth:`insertion`).
        """
        saved_q, saved_f = self.q(), self.finger_angles()
        self.set_kinematic(self.q())
        for j in FINGER_JOINTS + TIP_JOINTS:
            self.client.resetJointState(self.body, j, 0.0)
        p, R = self.tool_pose()
        gaps = []
        for x in depths:
            o = p + R[:, 0] * x
            hits = [self.client.rayTest(o.tolist(), (o + s * 0.2 * R[:, 1]).tolist())[0] for s in (1, -1)]
            gaps.append(sum(h[2] * 0.2 for h in hits) if all(h[0] == self.body for h in hits) else np.nan)
        for j, a in zip(FINGER_JOINTS, saved_f):
            self.client.resetJointState(self.body, j, float(a))
        self.set_kinematic(saved_q)
        return np.asarray(depths, float), np.asarray(gaps, float)

    def insertion(self, width: float, margin: float = 0.004) -> float:
        """How far past an object's near surface the tool origin can go before the open V of the fingers is narrower than ``width`` + ``margin``."""
        if not hasattr(self, "_gap"):
            self._gap = self.gap_profile()
        x, g = self._gap
        ok = np.isfinite(g)
        x, g = x[ok], g[ok]
        k = int(np.argmin(g)) + 1                 # from the tips to the narrowest point of the V
        x, g = x[:k][::-1], g[:k][::-1]           # gap increasing
        return float(-np.interp(width + margin, g, x))

    # --- contacts ----------------------------------------------------------------------
    def touching(self, body, links=None, margin: float = 0.0) -> bool:
        """Whether any arm link (or one of ``links``) is within ``margin`` of ``body``."""
        closest = self.client.getClosestPoints
        if links is None:                 # all links past the base: one query over the whole arm
            return any(pt[3] >= 2 for pt in closest(self.body, body, margin))
        return any(closest(self.body, body, margin, linkIndexA=link) for link in links)

    def closing_clearance(self, body, angles=None, reach: float = 0.05) -> float:
        """Smallest distance between the fingers and ``body`` while they close from open to
        ``finger_close`` at the current arm pose, set kinematically (negative: they would
        dig into it; ``reach`` where they stay farther). The fingers are left open."""
        c = self.client
        angles = np.linspace(0.0, self.cfg.finger_close, 7) if angles is None else angles
        best = reach
        for angle in angles:
            for j in FINGER_JOINTS:
                c.resetJointState(self.body, j, float(angle))
            for j in TIP_JOINTS:
                c.resetJointState(self.body, j, float(angle) * self.cfg.tip_ratio)
            for link in FINGER_LINKS:
                for pt in c.getClosestPoints(self.body, body, reach, linkIndexA=link):
                    best = min(best, float(pt[8]))
        for j in FINGER_JOINTS + TIP_JOINTS:
            c.resetJointState(self.body, j, 0.0)
        return best

    def finger_contacts(self, body) -> int:
        """Number of contact points between the fingers and ``body`` (after a simulation step)."""
        return sum(len(self.client.getContactPoints(self.body, body, linkIndexA=link)) for link in FINGER_LINKS)


def measure_opening(client=None) -> float:
    """The JACO2 hand's widest opening: the smallest gap between its two finger pads, fingers open (metres).

    Examples
    --------
    >>> round(measure_opening(), 3)
    0.12
    """
    own = client is None
    if own:
        client = new_client()
    try:
        arm = Jaco2(client)
        arm.reset(HOME, fingers=0.0)
        pts = client.getClosestPoints(arm.body, arm.body, 1.0, linkIndexA=TIP_JOINTS[0], linkIndexB=TIP_JOINTS[1])
        gap = min(pt[8] for pt in pts)
        client.removeBody(arm.body)
        return float(gap)
    finally:
        if own:
            client.disconnect()


def new_client(gui: bool = False):
    """A fresh pybullet client (DIRECT, no window), its start-up banner silenced."""
    with quiet_c_output():
        import pybullet
        from pybullet_utils import bullet_client

        return bullet_client.BulletClient(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
