"""Kinematics of the human throwing arm, after seed 000's Fig. 2(a).

The paper approximates the human arm by five joint movements about fixed axes and
describes them with Denavit-Hartenberg (DH) frames (seed 000, II.E). It writes each
link transform as ``A_i = Tz(theta_i) Tx(alpha_i)``, pure rotations without the link
translations; we use the standard DH link transform
``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`` so that the links have length.

Joints (all revolute; ``q`` in rad, shape (n, 5))
-------------------------------------------------
0. trunk yaw, about the vertical through the standing point (positive turns the
   chest toward +y, the thrower's left); it carries the shoulder, which therefore
   moves and has a velocity of its own;
1. shoulder flexion, about the lateral axis (positive swings the arm forward and up);
2. shoulder abduction, about the flexed arm's antero-posterior axis (positive lifts
   the right arm sideways, away from the body);
3. elbow flexion, about the lateral axis of the upper arm (positive bends the elbow);
4. wrist flexion, palmar positive.

``q = 0`` is the anatomical position: facing +x, the right arm hanging straight
down, palm forward. World frame as in :mod:`neurocoach.world.ring_throw` (origin at the
standing point on the floor, x forward, z up, y left), so the right shoulder is at
``(0, -w/2, h_s)`` at ``q = 0``.

DH table (standard convention, ``theta_i = q_i + offset_i``)
-------------------------------------------------------------
====  ============  ===========  =========  =======
 i    offset        d            a          alpha
====  ============  ===========  =========  =======
 1    0             h_s          0          +90 deg
 2    +90 deg       w / 2        0          -90 deg
 3    +180 deg      0            L_upper    -90 deg
 4    0             0            L_fore     0
 5    0             0            L_hand/2   0
====  ============  ===========  =========  =======

The origins of frames 2, 3, 4 and 5 are the shoulder, elbow, wrist and palm centre.

Anthropometry
-------------
Segment lengths as fractions of body height ``H`` from Winter, D. A. (2009),
*Biomechanics and Motor Control of Human Movement*, 4th ed., Wiley, Fig. 4.1 (after
Drillis & Contini 1966): shoulder (acromion) height 0.818 H, biacromial width
0.259 H, upper arm 0.186 H, forearm 0.146 H, hand 0.108 H; the palm centre (where the
ball sits) is taken at half the hand length. Default ``H = 1.75 m``.

Joint limits
------------
Active ranges of motion of healthy adults, American Academy of Orthopaedic Surgeons
(1965), *Joint Motion: Method of Measuring and Recording*, as tabulated in Norkin &
White, *Measurement of Joint Motion* (5th ed., 2016): shoulder flexion 180, extension
60, abduction 180, adduction 30 (past the body when flexed); elbow flexion 150; wrist
flexion 80, extension 70; thoracolumbar rotation 45 deg each way, widened to 60 deg
for the pelvis turning on the standing feet.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from neurocoach._validate import InputError, check_float

logger = logging.getLogger(__name__)

__all__ = [
    "N_JOINTS",
    "JOINT_NAMES",
    "JOINT_LIMITS_DEG",
    "JUNCTION_NAMES",
    "ACTION_DIMENSIONS",
    "WINTER_FRACTIONS",
    "dh_transform",
    "HumanArm",
]

#: Number of revolute joints in the arm model.
N_JOINTS: int = 5
#: Joint names, in the order of ``q``.
JOINT_NAMES: tuple[str, ...] = (
    "trunk_yaw",
    "shoulder_flexion",
    "shoulder_abduction",
    "elbow_flexion",
    "wrist_flexion",
)
#: Joint limits (lo, hi) in degrees, AAOS (1965) / Norkin & White (2016); see module notes.
JOINT_LIMITS_DEG: tuple[tuple[float, float], ...] = (
    (-60.0, 60.0),
    (-60.0, 180.0),
    (-30.0, 180.0),
    (0.0, 150.0),
    (-70.0, 80.0),
)
#: The junctions returned by :meth:`HumanArm.junction_positions_m`, in order.
JUNCTION_NAMES: tuple[str, ...] = ("shoulder", "elbow", "wrist", "palm")
#: Segment fractions of body height, Winter (2009) Fig. 4.1.
WINTER_FRACTIONS: dict[str, float] = {
    "shoulder_height": 0.818,
    "biacromial_width": 0.259,
    "upper_arm": 0.186,
    "forearm": 0.146,
    "hand": 0.108,
}
#: Names and units of the 18 action numbers (seed 000): shoulder, elbow and wrist
#: positions (m), then their velocities (m/s), x, y, z each, world frame.
ACTION_DIMENSIONS: tuple[str, ...] = tuple(
    [f"{j}_{ax}_m" for j in JUNCTION_NAMES[:3] for ax in "xyz"]
    + [f"{j}_v{ax}_mps" for j in JUNCTION_NAMES[:3] for ax in "xyz"]
)

_THETA_OFFSET_RAD = np.radians([0.0, 90.0, 180.0, 0.0, 0.0])
_ALPHA_RAD = np.radians([90.0, -90.0, -90.0, 0.0, 0.0])


def dh_transform(theta, d, a, alpha) -> np.ndarray:
    """Standard Denavit-Hartenberg link transform ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``.

    Parameters
    ----------
    theta : array-like
        Joint angle about the previous z axis (rad).
    d : array-like
        Offset along the previous z axis (m).
    a : array-like
        Link length along the new x axis (m).
    alpha : array-like
        Twist about the new x axis (rad).

    Returns
    -------
    ndarray of shape (..., 4, 4)
        Homogeneous transforms, the inputs broadcast together.
    """
    theta, d, a, alpha = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (theta, d, a, alpha))
    )
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    zero, one = np.zeros_like(theta), np.ones_like(theta)
    rows = [
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [zero, sa, ca, d],
        [zero, zero, zero, one],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def _as_joint_array(name: str, value: object) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape == (N_JOINTS,):
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != N_JOINTS:
        raise InputError(f"{name} must have shape (n, {N_JOINTS}); got shape {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite.")
    return arr


@dataclass(frozen=True)
class HumanArm:
    """A right arm of 5 revolute joints on a yawing trunk, sized from body height.

    Parameters
    ----------
    height_m : float, default 1.75
        Body height (m); every segment length is a Winter (2009) fraction of it.
    """

    height_m: float = 1.75

    def __post_init__(self) -> None:
        check_float("height_m", self.height_m, min_value=0.5, max_value=2.5)

    # ----------------------------------------------------------------- sizes
    @property
    def shoulder_height_m(self) -> float:
        """Acromion height above the floor (m), 0.818 H."""
        return WINTER_FRACTIONS["shoulder_height"] * self.height_m

    @property
    def shoulder_offset_m(self) -> float:
        """Lateral distance from the trunk axis to the shoulder (m), half of 0.259 H."""
        return 0.5 * WINTER_FRACTIONS["biacromial_width"] * self.height_m

    @property
    def upper_arm_m(self) -> float:
        """Shoulder-to-elbow length (m), 0.186 H."""
        return WINTER_FRACTIONS["upper_arm"] * self.height_m

    @property
    def forearm_m(self) -> float:
        """Elbow-to-wrist length (m), 0.146 H."""
        return WINTER_FRACTIONS["forearm"] * self.height_m

    @property
    def palm_m(self) -> float:
        """Wrist-to-palm-centre length (m), half the hand, 0.054 H."""
        return 0.5 * WINTER_FRACTIONS["hand"] * self.height_m

    def dh_parameters(self) -> dict[str, np.ndarray]:
        """Return the DH table as arrays of shape (5,).

        Keys ``theta_offset_rad`` (``theta_i = q_i + offset_i``), ``d_m``, ``a_m``, ``alpha_rad``.
        """
        return {
            "theta_offset_rad": _THETA_OFFSET_RAD.copy(),
            "d_m": np.array([self.shoulder_height_m, self.shoulder_offset_m, 0.0, 0.0, 0.0]),
            "a_m": np.array([0.0, 0.0, self.upper_arm_m, self.forearm_m, self.palm_m]),
            "alpha_rad": _ALPHA_RAD.copy(),
        }

    # ------------------------------------------------------------ kinematics
    def frames(self, q) -> np.ndarray:
        """Return the cumulative transforms ``0T0 ... 0T5``, shape (n, 6, 4, 4).

        Parameters
        ----------
        q : array-like of shape (n, 5)
            Joint angles (rad).
        """
        q = _as_joint_array("q", q)
        dh = self.dh_parameters()
        links = dh_transform(q + dh["theta_offset_rad"], dh["d_m"], dh["a_m"], dh["alpha_rad"])
        out = np.empty((q.shape[0], N_JOINTS + 1, 4, 4))
        out[:, 0] = np.eye(4)
        for i in range(N_JOINTS):
            out[:, i + 1] = out[:, i] @ links[:, i]
        return out

    def junction_positions_m(self, q) -> np.ndarray:
        """Shoulder, elbow, wrist and palm-centre positions, shape (n, 4, 3), world frame (m)."""
        return self.frames(q)[:, 2:, :3, 3]

    def junction_jacobians(self, q) -> np.ndarray:
        """Analytic Jacobians of the four junction positions, shape (n, 4, 3, 5) (m/rad).

        Column ``i`` of junction ``j`` is ``z_i x (p_j - o_i)`` for the joints upstream of
        the junction and zero otherwise (``z_i``, ``o_i``: axis and origin of frame i).
        """
        frames = self.frames(q)
        axes = frames[:, :N_JOINTS, :3, 2]  # (n, 5, 3): z_0..z_4
        origins = frames[:, :N_JOINTS, :3, 3]  # (n, 5, 3): o_0..o_4
        junctions = frames[:, 2:, :3, 3]  # (n, 4, 3): frames 2..5
        lever = junctions[:, :, None, :] - origins[:, None, :, :]  # (n, 4, 5, 3)
        cols = np.cross(np.broadcast_to(axes[:, None], lever.shape), lever)
        # junction j is the origin of frame j + 2: joints 0 .. j + 1 move it
        upstream = np.arange(N_JOINTS)[None, :] <= (np.arange(4)[:, None] + 1)
        cols = cols * upstream[None, :, :, None]
        return np.swapaxes(cols, -1, -2)

    def palm_jacobian(self, q) -> np.ndarray:
        """Jacobian of the palm-centre position, shape (n, 3, 5) (m/rad)."""
        return self.junction_jacobians(q)[:, 3]

    def junction_velocities_mps(self, q, qdot) -> np.ndarray:
        """Junction velocities ``J(q) qdot``, shape (n, 4, 3), world frame (m/s).

        Parameters
        ----------
        q : array-like of shape (n, 5)
            Joint angles (rad).
        qdot : array-like of shape (n, 5)
            Joint angular velocities (rad/s).
        """
        q = _as_joint_array("q", q)
        qdot = _as_joint_array("qdot", qdot)
        if qdot.shape != q.shape:
            raise InputError(f"qdot must have the shape of q {q.shape}; got {qdot.shape}.")
        return np.einsum("njik,nk->nji", self.junction_jacobians(q), qdot)

    def action_vector(self, q, qdot) -> np.ndarray:
        """The paper's 18-number action, shape (n, 18); see :data:`ACTION_DIMENSIONS`.

        Shoulder, elbow and wrist positions (m, x y z each), then their velocities (m/s).
        """
        pos = self.junction_positions_m(q)[:, :3].reshape(-1, 9)
        vel = self.junction_velocities_mps(q, qdot)[:, :3].reshape(-1, 9)
        return np.concatenate([pos, vel], axis=1)

    def release(self, q, qdot) -> tuple[np.ndarray, np.ndarray]:
        """Ball release state: palm-centre position (n, 3) m and velocity (n, 3) m/s.

        The ball leaves the hand with the palm centre's velocity.
        """
        q = _as_joint_array("q", q)
        frames = self.frames(q)
        position = frames[:, 5, :3, 3]
        velocity = self.junction_velocities_mps(q, qdot)[:, 3]
        return position, velocity

    # ---------------------------------------------------------------- limits
    @staticmethod
    def joint_limits_rad() -> np.ndarray:
        """Joint limits, shape (5, 2), rad (lo, hi)."""
        return np.radians(np.asarray(JOINT_LIMITS_DEG))

    def within_limits(self, q) -> np.ndarray:
        """Whether every joint of each posture is within its limits, shape (n,) bool."""
        q = _as_joint_array("q", q)
        lim = self.joint_limits_rad()
        return np.all((q >= lim[:, 0]) & (q <= lim[:, 1]), axis=1)

    def clip_to_limits(self, q) -> np.ndarray:
        """Return ``q`` (n, 5) clipped into the joint limits (rad)."""
        q = _as_joint_array("q", q)
        lim = self.joint_limits_rad()
        return np.clip(q, lim[:, 0], lim[:, 1])
