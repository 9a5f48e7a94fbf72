"""Kinematics of the Kinova JACO2 6-DoF arm (curved, non-spherical wrist), and the
mapping from a human throw onto it.

Source of the numbers
---------------------
Kinova's "DH parameters" document for the JACO2 6-DoF curved-wrist arm, as transcribed
in two maintained code bases that we checked against each other:

* WPI's ``wpi_jaco_wrapper`` (``jaco_kinematics.h``/``.cpp``, docs.ros.org, indigo API):
  ``J2D1 = 0.2755, J2D2 = 0.4100, J2D3 = 0.2073, J2D4 = J2D5 = 0.0741, J2D6 = 0.1600,
  J2E2 = 0.0098`` m, wrist angle ``aa = 30 deg`` for JACO2, and
  ``d4b = D3 + sin(aa)/sin(2aa) D4``, ``d5b = sin(aa)/sin(2aa) (D4 + D5)``,
  ``d6b = sin(aa)/sin(2aa) D5 + D6``, ``d = (D1, 0, -e2, -d4b, -d5b, -d6b)``,
  ``a = (0, D2, 0, 0, 0, 0)``.
* Peter Corke's Robotics Toolbox (``mdl_jaco.m`` and ``mdl_mico.m``, after Kinova's
  "DH Parameters of Jaco" v1.0.8 and "of Mico" v1.0.1): the classic DH table
  ``alpha = (pi/2, pi, pi/2, 2aa, 2aa, pi)`` and the offsets between Kinova's joint
  ("physical") angles and the DH algorithm's angles, joint 1 flipped:
  ``theta = (-q1, q2 - 90 deg, q3 + 90 deg, q4, q5 - 180 deg, q6 + 90 deg)`` (the
  Mico/JACO2 curved wrist; the older JACO1 used +100 deg on joint 6).

Joint-angle convention
----------------------
``q`` (rad, shape (6,)) is Kinova's physical joint angle, and it is *exactly* the joint
coordinate of dm_control's Jaco MJCF (``joint_1`` ... ``joint_6`` of
:func:`neurocoach.world.assets.jaco_arm_xml`). We found this by analysis: composing the
DH chain with the offsets above, with ``q`` taken as the MJCF's joint values,
reproduces MuJoCo's hand frame, orientation included, to 1e-6 for random postures,
while any other quarter-turn offset or a flipped joint misses by centimetres
(``tests/test_jaco_kinematics.py``). The DH angles are :func:`dh_angles`. The base
frame is the MJCF's ``b_base`` frame: z up along joint 1, origin at the bottom of the
base.

End-effector point
------------------
The *grip point*: the origin of the DH frame 6, on the axis of joint 6, D6 = 0.160 m
beyond the last wrist joint. In dm_control's model it is the site ``gripsite`` of the
Kinova three-finger hand (``jaco_hand.xml``, 0.159 m from ``wristsite``), which
:mod:`neurocoach.robot.jaco_scene` attaches at the arm's ``wristsite``. The two differ
by about 1 mm (0.160 vs 0.159 m, plus a 0.1 mm side offset).

Joint limits
------------
Joints 2 and 3: 47-313 deg and 19-341 deg, the ranges of dm_control's model, taken as
the arm's mechanical stops. Joints 1, 4, 5 and 6 have no range in the model (they turn
without stops); we bound them to one turn either way, [-2 pi, 2 pi], so that angles
stay unique enough to plan with.

Inverse kinematics
------------------
Two stages. First, damped least squares (Wampler 1986; Buss 2004) on the analytic
Jacobian of the DH chain from ``q0``, joint limits enforced by clipping: it moves little,
so a redundant (position-only) target is met near the start posture. When that fails,
scipy's bounded trust-region least squares (``scipy.optimize.least_squares``,
``method="trf"``, the joint limits as its bounds) runs from ``q0`` and then from a fixed,
scrambled Sobol set of starts over the joint space (``scipy.stats.qmc``; seeded, so every
call is deterministic), on the position error and the rotation matrix's error (scaled by
0.1 m, so 1 mrad weighs 0.1 mm), with their exact Jacobian. The JACO2's wrist has no
spherical centre, so the textbook closed form (the wrist centre first, then the wrist's
three angles) does not apply, and we know of no maintained solver for it. Measured
(``benchmarks/bench_jaco.py``): of 2,000 poses drawn by forward kinematics of postures
inside the limits, every one is solved to within 0.1 mm and 1 mrad; the damped first
stage alone solved 88.5 % of 200. ikpy (4.2.1 on PyPI) was not used: it would need this
chain described again as its own link objects, while these solvers work on the one
kinematic model tested against MuJoCo. A target no start reaches raises
:class:`InputError` that reports the nearest pose found; the solver never returns a pose
that misses the target.

Human throw to robot (seed 000, II.E)
-------------------------------------
The robot stands where the thrower stood: its base on the vertical through the
thrower's standing point (the ring-throw world's origin), raised so that the shoulder
joint (joint 2, D1 above the base) is at the human shoulder height. The release point
and velocity of the human throw (the palm, :meth:`HumanArm.release`) are what the
robot reproduces at its grip point: IK for the position, ``qdot = J^+ v`` for the
velocity. The waist joint takes the pan angle: a throw at pan 0 turned by ``pan``
about the vertical is the same joint motion with joint 1 turned by ``-pan`` (joint 1
is flipped in the DH table), so :func:`throw_to_joints` solves the box-frame throw once
and adds the pan on the waist.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import qmc

from neurocoach._validate import InputError
from neurocoach.people.arm import HumanArm, dh_transform
from neurocoach.people.throw_parameters import ThrowParameters

logger = logging.getLogger(__name__)

__all__ = [
    "N_JOINTS",
    "KINOVA_LENGTHS_M",
    "WRIST_ANGLE_RAD",
    "DH_ALPHA_RAD",
    "DH_A_M",
    "DH_D_M",
    "DH_SIGN",
    "DH_OFFSET_RAD",
    "JOINT_LIMITS_RAD",
    "HOME_Q",
    "IK_ROTATION_SCALE_M",
    "IK_GLOBAL_STARTS",
    "MAX_REACH_M",
    "dh_angles",
    "Jaco",
    "JacoThrow",
    "throw_to_joints",
    "default_robot",
]

#: Number of arm joints.
N_JOINTS: int = 6
#: Kinova's JACO2 lengths (m): D1..D6 and the elbow's lateral offset e2.
KINOVA_LENGTHS_M: dict[str, float] = {
    "D1": 0.2755, "D2": 0.4100, "D3": 0.2073, "D4": 0.0741, "D5": 0.0741,
    "D6": 0.1600, "e2": 0.0098,
}
#: Half the bend of each 60-degree wrist segment, ``aa`` (rad).
WRIST_ANGLE_RAD: float = np.pi / 6

_L = KINOVA_LENGTHS_M
_SA_S2A = np.sin(WRIST_ANGLE_RAD) / np.sin(2 * WRIST_ANGLE_RAD)
_D4B = _L["D3"] + _SA_S2A * _L["D4"]
_D5B = _SA_S2A * (_L["D4"] + _L["D5"])
_D6B = _SA_S2A * _L["D5"] + _L["D6"]

#: Classic DH link twists (rad).
DH_ALPHA_RAD = np.array([np.pi / 2, np.pi, np.pi / 2, 2 * WRIST_ANGLE_RAD,
                         2 * WRIST_ANGLE_RAD, np.pi])
#: Classic DH link lengths (m).
DH_A_M = np.array([0.0, _L["D2"], 0.0, 0.0, 0.0, 0.0])
#: Classic DH link offsets (m).
DH_D_M = np.array([_L["D1"], 0.0, -_L["e2"], -_D4B, -_D5B, -_D6B])
#: ``theta_i = DH_SIGN_i q_i + DH_OFFSET_RAD_i`` (Kinova physical angle to DH angle).
DH_SIGN = np.array([-1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
#: See :data:`DH_SIGN`.
DH_OFFSET_RAD = np.radians([0.0, -90.0, 90.0, 0.0, -180.0, 90.0])
#: Joint limits (lo, hi), rad, shape (6, 2); see the module notes.
JOINT_LIMITS_RAD = np.array([
    [-2 * np.pi, 2 * np.pi],
    [np.radians(47.0), np.radians(313.0)],
    [np.radians(19.0), np.radians(341.0)],
    [-2 * np.pi, 2 * np.pi],
    [-2 * np.pi, 2 * np.pi],
    [-2 * np.pi, 2 * np.pi],
])
#: The IK start for throws (rad): upper arm 45 deg up and forward, forearm 45 deg down
#: and forward, the grip point to the right of the wrist (-y), facing +x. Chosen by
#: hand with :meth:`Jaco.forward`; it is only a start, near the human release region.
HOME_Q = np.radians([180.0, 225.0, 90.0, 0.0, 180.0, 0.0])
#: Weight of the rotation matrix's error against the position error in the second IK
#: stage (m): a rotation error of 1 mrad counts as 0.1 mm.
IK_ROTATION_SCALE_M: float = 0.1
#: Farthest the grip point can be from the shoulder (the origin of DH frame 1, D1 above
#: the base), m: the sum of the later links' lengths, an upper bound (triangle inequality).
MAX_REACH_M: float = float(np.hypot(DH_A_M[1:], DH_D_M[1:]).sum())
#: Number of Sobol starts the second IK stage may try after ``q0``.
IK_GLOBAL_STARTS: int = 64


@functools.cache
def _global_starts() -> np.ndarray:
    """The second IK stage's starts (rad), shape (IK_GLOBAL_STARTS, 6), fixed by seed 0.

    The turning joints (1, 4, 5, 6) are drawn over one turn, [-pi, pi]: every angle is
    there modulo a turn; joints 2 and 3 over their stops.
    """
    lo, hi = JOINT_LIMITS_RAD[:, 0].copy(), JOINT_LIMITS_RAD[:, 1].copy()
    turning = [0, 3, 4, 5]
    lo[turning], hi[turning] = -np.pi, np.pi
    unit = qmc.Sobol(N_JOINTS, scramble=True, seed=0).random(IK_GLOBAL_STARTS)
    starts = qmc.scale(unit, lo, hi)
    starts.setflags(write=False)
    return starts


def dh_angles(q) -> np.ndarray:
    """DH algorithm angles ``theta = DH_SIGN q + DH_OFFSET_RAD`` (rad), shape of ``q``."""
    return DH_SIGN * np.asarray(q, dtype=float) + DH_OFFSET_RAD


def _check_q(name: str, q: object) -> np.ndarray:
    arr = np.asarray(q, dtype=float)
    if arr.shape != (N_JOINTS,):
        raise InputError(f"{name} must have shape ({N_JOINTS},) (rad); got shape {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite; got {arr.tolist()}.")
    return arr


def _check_vector(name: str, v: object) -> np.ndarray:
    arr = np.asarray(v, dtype=float)
    if arr.shape != (3,):
        raise InputError(f"{name} must have shape (3,); got shape {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite; got {arr.tolist()}.")
    return arr


def _rotation_error(R_target: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Axis-angle vector (rad, world frame) that turns ``R`` into ``R_target``."""
    Re = R_target @ R.T
    cos = np.clip((np.trace(Re) - 1.0) / 2.0, -1.0, 1.0)
    angle = np.arccos(cos)
    axis = np.array([Re[2, 1] - Re[1, 2], Re[0, 2] - Re[2, 0], Re[1, 0] - Re[0, 1]])
    s = np.sin(angle)
    if s < 1e-9:
        if angle < 1e-6:
            return 0.5 * axis
        # angle near pi: axis from the symmetric part
        w, v = np.linalg.eigh((Re + Re.T) / 2)
        return angle * v[:, np.argmax(w)]
    return angle * axis / (2 * s)


@dataclass(frozen=True)
class Jaco:
    """The JACO2 6-DoF arm's DH kinematics, its base placed in the world.

    Parameters
    ----------
    base_position_m : tuple of 3 floats, default (0, 0, 0)
        Position of the base frame (the MJCF's ``b_base``) in the world (m); the base
        is upright, its axes parallel to the world's.
    """

    base_position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        base = _check_vector("base_position_m", self.base_position_m)
        object.__setattr__(self, "base_position_m", tuple(float(x) for x in base))

    # ---------------------------------------------------------------- forward
    def frames(self, q) -> np.ndarray:
        """World transforms of DH frames 0..6, shape (7, 4, 4); frame 6 is the grip point.

        Parameters
        ----------
        q : array-like of shape (6,)
            Kinova joint angles (rad), the MJCF's joint coordinates, within
            :data:`JOINT_LIMITS_RAD` (a posture past a stop raises InputError).
        """
        q = self.check_limits(q)
        links = dh_transform(dh_angles(q), DH_D_M, DH_A_M, DH_ALPHA_RAD)
        out = np.empty((N_JOINTS + 1, 4, 4))
        out[0] = np.eye(4)
        out[0, :3, 3] = self.base_position_m
        for i in range(N_JOINTS):
            out[i + 1] = out[i] @ links[i]
        return out

    def forward(self, q) -> np.ndarray:
        """Homogeneous transform of the end effector (grip point), shape (4, 4), world frame.

        Parameters
        ----------
        q : array-like of shape (6,)
            Kinova joint angles (rad).

        Returns
        -------
        ndarray of shape (4, 4)
            Rotation (the DH frame 6 axes, equal to the hand's ``gripsite`` frame in
            dm_control's model) and position (m) of the grip point.
        """
        return self.frames(q)[-1]

    def jacobian(self, q) -> np.ndarray:
        """Geometric Jacobian of the grip point, shape (6, 6): rows linear (m/rad) then angular.

        Column ``i`` is ``s_i [z_i x (p - o_i); z_i]`` with ``z_i``, ``o_i`` the axis and
        origin of DH frame ``i`` and ``s_i`` = :data:`DH_SIGN` (joint 1 turns against
        its DH angle).
        """
        frames = self.frames(q)
        z = frames[:N_JOINTS, :3, 2]
        o = frames[:N_JOINTS, :3, 3]
        p = frames[-1, :3, 3]
        lin = np.cross(z, p - o) * DH_SIGN[:, None]
        ang = z * DH_SIGN[:, None]
        return np.concatenate([lin.T, ang.T], axis=0)

    # ----------------------------------------------------------------- limits
    @staticmethod
    def joint_limits_rad() -> np.ndarray:
        """Joint limits (lo, hi), shape (6, 2), rad."""
        return JOINT_LIMITS_RAD.copy()

    def check_limits(self, q, name: str = "q") -> np.ndarray:
        """Return ``q`` (6,) if every joint is within its limits, else raise InputError."""
        q = _check_q(name, q)
        lo, hi = JOINT_LIMITS_RAD[:, 0], JOINT_LIMITS_RAD[:, 1]
        bad = np.flatnonzero((q < lo) | (q > hi))
        if bad.size:
            i = int(bad[0])
            raise InputError(
                f"{name}[{i}] (joint {i + 1}) must lie in [{np.degrees(lo[i]):.1f}, "
                f"{np.degrees(hi[i]):.1f}] deg; got {np.degrees(q[i]):.2f} deg."
            )
        return q

    # ---------------------------------------------------------------- inverse
    def inverse(
        self,
        T,
        q0=None,
        *,
        position_only: bool = False,
        tolerance_m: float = 1e-4,
        tolerance_rad: float = 1e-3,
        damping: float = 0.02,
        iterations: int = 300,
        restarts: int = IK_GLOBAL_STARTS,
    ) -> np.ndarray:
        """Joint angles that put the grip point at pose ``T``.

        Parameters
        ----------
        T : array-like of shape (4, 4), or of shape (3,) with ``position_only``
            Target pose (world frame; m). With ``position_only`` only its position
            counts (a 4 x 4 or a 3-vector).
        q0 : array-like of shape (6,), optional
            Starting posture (rad), within limits; default :data:`HOME_Q`. The solver
            stays near it (damped least squares moves little).
        position_only : bool, default False
            Solve for the position alone (3 equations, 6 unknowns: the least-change
            solution from ``q0``).
        tolerance_m, tolerance_rad : float
            Accepted position (m) and orientation (rad) error.
        damping : float
            Damped-least-squares factor ``lambda``: ``dq = J^T (J J^T + lambda^2 I)^-1 e``.
        iterations : int
            Steps of the first stage.
        restarts : int
            Starts of the second stage, after ``q0``, when the first fails: the first
            ``restarts`` of the fixed Sobol set (at most :data:`IK_GLOBAL_STARTS`).

        Returns
        -------
        ndarray of shape (6,)
            Joint angles (rad) within :data:`JOINT_LIMITS_RAD`.

        Raises
        ------
        InputError
            Wrong shapes, NaN, ``q0`` outside the limits, or a target the arm cannot
            reach within its limits (the message gives the nearest pose found).
        """
        arr = np.asarray(T, dtype=float)
        if position_only and arr.shape == (3,):
            target_p, target_R = arr, None
        elif arr.shape == (4, 4):
            target_p, target_R = arr[:3, 3], (None if position_only else arr[:3, :3])
        else:
            want = "(4, 4) or (3,)" if position_only else "(4, 4)"
            raise InputError(f"T must have shape {want}; got shape {arr.shape}.")
        if not np.all(np.isfinite(arr)):
            raise InputError("T must be finite (no NaN or inf).")
        if target_R is not None:
            if not np.allclose(target_R @ target_R.T, np.eye(3), atol=1e-6) or not np.isclose(
                np.linalg.det(target_R), 1.0, atol=1e-6
            ):
                raise InputError("T[:3, :3] must be a rotation matrix (orthonormal, det +1).")
        q_start = HOME_Q.copy() if q0 is None else self.check_limits(q0, "q0")
        tolerance = (tolerance_m, tolerance_rad)
        q, err = self._damped_least_squares(target_p, target_R, q_start, damping, iterations,
                                            tolerance)
        if err[0] <= tolerance_m and err[1] <= tolerance_rad:
            return q
        best_q, best_err = q, err
        shoulder = np.array(self.base_position_m) + [0.0, 0.0, DH_D_M[0]]
        too_far = float(np.linalg.norm(target_p - shoulder)) > MAX_REACH_M + tolerance_m
        for start in [] if too_far else [q_start, *_global_starts()[:restarts]]:
            q, err = self._bounded_least_squares(target_p, target_R, start)
            if err[0] <= tolerance_m and err[1] <= tolerance_rad:
                return q
            if err[0] + 0.1 * err[1] < best_err[0] + 0.1 * best_err[1]:
                best_q, best_err = q, err
        nearest = self.forward(best_q)
        what = "position" if target_R is None else "pose"
        why = (f" ({np.linalg.norm(target_p - shoulder):.3f} m from the shoulder; the arm "
               f"reaches {MAX_REACH_M:.3f} m at most)") if too_far else ""
        raise InputError(
            f"T: target {what} at {np.round(target_p, 4).tolist()} m is outside the arm's "
            f"reach within its joint limits{why}; the nearest reachable pose found has its grip "
            f"point at {np.round(nearest[:3, 3], 4).tolist()} m ({best_err[0]:.4f} m away"
            + ("" if target_R is None else f", {np.degrees(best_err[1]):.1f} deg off")
            + f") with q = {np.round(np.degrees(best_q), 2).tolist()} deg."
        )

    def _pose_error(self, target_p, target_R, q) -> tuple[float, float]:
        """Position (m) and rotation (rad) error of posture ``q`` against the target."""
        F = self.forward(q)
        err_p = float(np.linalg.norm(target_p - F[:3, 3]))
        if target_R is None:
            return err_p, 0.0
        return err_p, float(np.linalg.norm(_rotation_error(target_R, F[:3, :3])))

    def _damped_least_squares(self, target_p, target_R, q, damping, iterations, tolerance):
        """First IK stage: damped least squares from ``q``.

        Returns the first posture within ``tolerance`` (m, rad), else the best one met,
        with its error.
        """
        lo, hi = JOINT_LIMITS_RAD[:, 0], JOINT_LIMITS_RAD[:, 1]
        best_q, best_err = q, (np.inf, np.inf)
        for _ in range(iterations + 1):
            F = self.forward(q)
            e_p = target_p - F[:3, 3]
            J = self.jacobian(q)
            if target_R is None:
                e, J = e_p, J[:3]
                err = (float(np.linalg.norm(e_p)), 0.0)
            else:
                e_r = _rotation_error(target_R, F[:3, :3])
                e = np.concatenate([e_p, e_r])
                err = (float(np.linalg.norm(e_p)), float(np.linalg.norm(e_r)))
            if err[0] <= tolerance[0] and err[1] <= tolerance[1]:
                return q, err
            if err[0] + 0.1 * err[1] < best_err[0] + 0.1 * best_err[1]:
                best_q, best_err = q, err
            step = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(len(e)), e)
            norm = np.linalg.norm(step)
            if norm > 0.3:  # keep each step in the Jacobian's linear range
                step *= 0.3 / norm
            q = np.clip(q + step, lo, hi)
        return best_q, best_err

    def _bounded_least_squares(self, target_p, target_R, q):
        """Second IK stage from one start: scipy's bounded least squares, exact Jacobian.

        The residual is the grip point's position error (3,) and, for a pose, the rotation
        matrix's error column by column times :data:`IK_ROTATION_SCALE_M` (9,); column k of
        ``R`` moves as ``omega_i x R[:, k]`` with joint i.
        """
        scale = IK_ROTATION_SCALE_M

        def residual(x):
            F = self.forward(x)
            if target_R is None:
                return F[:3, 3] - target_p
            return np.concatenate([F[:3, 3] - target_p, scale * (F[:3, :3] - target_R).T.ravel()])

        def jacobian(x):
            J = self.jacobian(x)
            if target_R is None:
                return J[:3]
            R = self.forward(x)[:3, :3]
            columns = [scale * np.cross(J[3:].T, R[:, k]).T for k in range(3)]
            return np.concatenate([J[:3], *columns])

        lo, hi = JOINT_LIMITS_RAD[:, 0], JOINT_LIMITS_RAD[:, 1]
        fit = least_squares(residual, np.clip(q, lo, hi), jac=jacobian, bounds=(lo, hi),
                            method="trf", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=100)
        q = np.clip(fit.x, lo, hi)
        return q, self._pose_error(target_p, target_R, q)

    def joint_velocities(self, q, velocity_mps, *, tolerance_mps: float = 1e-6) -> np.ndarray:
        """Least-norm joint velocities giving the grip point a linear velocity.

        Parameters
        ----------
        q : array-like of shape (6,)
            Posture (rad).
        velocity_mps : array-like of shape (3,)
            Wanted grip-point velocity, world frame (m/s).

        Returns
        -------
        ndarray of shape (6,)
            ``qdot = J_p^+ v`` (rad/s).

        Raises
        ------
        InputError
            At a singular posture where ``v`` cannot be produced.
        """
        q = self.check_limits(q)
        v = _check_vector("velocity_mps", velocity_mps)
        J = self.jacobian(q)[:3]
        qdot = np.linalg.pinv(J) @ v
        residual = float(np.linalg.norm(J @ qdot - v))
        if residual > tolerance_mps * max(1.0, float(np.linalg.norm(v))):
            raise InputError(
                f"velocity_mps {v.tolist()} cannot be produced at q = "
                f"{np.round(np.degrees(q), 2).tolist()} deg (singular posture; "
                f"nearest velocity is {residual:.3g} m/s away)."
            )
        return qdot


# ---------------------------------------------------------------- human to robot
def default_robot(human: HumanArm | None = None) -> Jaco:
    """The Jaco standing where the thrower stood (see the module notes).

    Its base is on the vertical through the ring-throw world's origin, at height
    ``human.shoulder_height_m - D1``, so that joint 2 is at the human shoulder height.

    Parameters
    ----------
    human : HumanArm, optional
        The demonstrator whose shoulder height is matched; default ``HumanArm()``.
    """
    human = human or HumanArm()
    return Jaco((0.0, 0.0, human.shoulder_height_m - KINOVA_LENGTHS_M["D1"]))


@dataclass(frozen=True)
class JacoThrow:
    """A throw as the Jaco performs it.

    Parameters
    ----------
    q : ndarray of shape (6,)
        Release posture (rad), Kinova angles.
    qdot : ndarray of shape (6,)
        Joint velocities at release (rad/s).
    release_position_m, release_velocity_mps : ndarray of shape (3,)
        Grip-point position (m) and velocity (m/s) at release, world frame (DH model).
    """

    q: np.ndarray
    qdot: np.ndarray
    release_position_m: np.ndarray
    release_velocity_mps: np.ndarray


def throw_to_joints(
    throw: ThrowParameters,
    pan_rad: float,
    *,
    robot: Jaco | None = None,
    q0=None,
) -> JacoThrow:
    """Map a human throw (box frame, pan 0) onto the Jaco facing a box at ``pan_rad``.

    Parameters
    ----------
    throw : ThrowParameters
        A box-frame throw (as the throw library stores them): the palm's release
        position (m) and velocity (m/s) at pan 0; its human joint angles are not used
        (the arms differ; the release is what the throw is).
    pan_rad : float
        The box's pan (rad); the waist joint takes it.
    robot : Jaco, optional
        Default: the base on the thrower's vertical with the shoulder joint at the
        default human's shoulder height (``HumanArm()``).
    q0 : array-like of shape (6,), optional
        IK start; default :data:`HOME_Q`.

    Returns
    -------
    JacoThrow
        Joint angles and velocities, and the grip point's release state they give.

    Raises
    ------
    InputError
        The release point is out of the arm's reach, or ``pan_rad`` is not finite.
    """
    if not np.isfinite(pan_rad):
        raise InputError(f"pan_rad must be finite; got {pan_rad!r}.")
    robot = robot or default_robot()
    p = _check_vector("release_position_m", throw.release_position_m)
    v = _check_vector("release_velocity_mps", throw.release_velocity_mps)
    q = robot.inverse(p, q0, position_only=True)
    qdot = robot.joint_velocities(q, v)
    reached = robot.forward(q)[:3, 3]
    q = q.copy()
    q[0] -= pan_rad  # joint 1 is flipped: +pan about the world vertical is -q1
    if not JOINT_LIMITS_RAD[0, 0] <= q[0] <= JOINT_LIMITS_RAD[0, 1]:
        q[0] -= np.sign(q[0]) * 2 * np.pi
    c, s = np.cos(pan_rad), np.sin(pan_rad)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    position = robot.forward(q)[:3, 3]
    velocity = robot.jacobian(q)[:3] @ qdot
    base = np.array(robot.base_position_m)
    expected = rot @ (reached - base) + base
    assert np.allclose(position, expected, atol=1e-6), "waist rotation must turn the throw"
    assert np.allclose(velocity, rot @ v, atol=1e-6)
    return JacoThrow(q, qdot, position, velocity)
