"""The MuJoCo Jaco as a :class:`~neurocoach.robot.safety.RobotArm`: joint moves in control ticks.

:class:`JacoArm` drives the arm of :class:`~neurocoach.robot.jaco_scene.JacoThrowScene`
(dm_control's Kinova JACO2 in MuJoCo) from its posture to a target posture along a
minimum-jerk path in joint space, advancing MuJoCo's kinematics one control tick at a
time, so the live loop's safety (:class:`~neurocoach.robot.safety.SafeRobot`) can halt
it between any two ticks. Targets are checked against the arm's joint limits.
"""

from __future__ import annotations

import mujoco
import numpy as np

from neurocoach._validate import InputError, check_float
from neurocoach.robot.jaco import HOME_Q, N_JOINTS
from neurocoach.robot.jaco_scene import JacoThrowScene

__all__ = ["JacoArm"]


class JacoArm:
    """The Jaco in MuJoCo, moved by control ticks.

    Parameters
    ----------
    scene : JacoThrowScene, optional
        The scene to move (default: a new one).
    move_s : float
        Duration of one move, s.

    Attributes
    ----------
    q : ndarray, shape (6,)
        Kinova joint angles now, rad.
    """

    def __init__(self, scene: JacoThrowScene | None = None, move_s: float = 1.0) -> None:
        self.scene = scene or JacoThrowScene()
        self.move_s = check_float("move_s", move_s, min_value=0.01, max_value=30.0)
        self.q = np.array(HOME_Q, float)
        self._from = self._to = self.q.copy()
        self._elapsed_s = self.move_s
        self._apply()

    def _apply(self) -> None:
        s = self.scene
        s.data.qpos[s._arm_qpos] = self.q
        mujoco.mj_kinematics(s.model, s.data)

    def start_motion(self, target) -> None:
        """Move to the posture ``target`` (6,), rad, within the joint limits."""
        q = np.asarray(target, float)
        if q.shape != (N_JOINTS,) or not np.all(np.isfinite(q)):
            raise InputError(f"target must be a finite posture of shape (6,); got {target!r}.")
        self.scene.robot.check_limits(q, "target")
        self._from, self._to, self._elapsed_s = self.q.copy(), q, 0.0

    def step(self, dt_s: float) -> bool:
        """Advance by ``dt_s``; True while the move is under way."""
        self._elapsed_s = min(self.move_s, self._elapsed_s + dt_s)
        s = self._elapsed_s / self.move_s
        self.q = self._from + (10 * s**3 - 15 * s**4 + 6 * s**5) * (self._to - self._from)
        self._apply()
        return self._elapsed_s < self.move_s

    def halt(self) -> None:
        """Stop where the arm is."""
        self._from = self._to = self.q.copy()
        self._elapsed_s = self.move_s

    def grip_position_m(self) -> np.ndarray:
        """MuJoCo's grip point now, world frame (m)."""
        s = self.scene
        return s.data.site_xpos[s._site].copy()
