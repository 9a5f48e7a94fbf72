"""Seed 001's 2-DoF arm as a :class:`~neurocoach.robot.safety.RobotArm`: a smooth move to a basket.

The arm of :mod:`neurocoach.world.baskets` (a base joint that turns, a prismatic joint
that lengthens) moves from where it is to a basket's joint positions
(:func:`~neurocoach.world.baskets.basket_joints`) along a minimum-jerk profile lasting
``move_s`` seconds (0.5 s by default), then back to the start when asked. Seed 001's
robot was virtual, shown on a screen; this is the motion the participant screen draws.
"""

from __future__ import annotations

import numpy as np

from neurocoach._validate import check_float, check_int
from neurocoach.world.baskets import START_EXTENSION_M, basket_joints

__all__ = ["START_JOINTS", "BasketArm"]

#: Joint positions at the start: pointing straight ahead, retracted.
START_JOINTS = np.array([0.0, START_EXTENSION_M])


class BasketArm:
    """The five-basket arm, moved by control ticks.

    Parameters
    ----------
    move_s : float
        Duration of one move, s.

    Attributes
    ----------
    joints : ndarray, shape (2,)
        Base angle (rad) and extension (m) now.
    target_basket : int or None
        The basket of the current or last motion (None: the start position).
    """

    def __init__(self, move_s: float = 0.5) -> None:
        self.move_s = check_float("move_s", move_s, min_value=0.01, max_value=10.0)
        self.joints = START_JOINTS.copy()
        self.target_basket: int | None = None
        self._from = self.joints.copy()
        self._to = self.joints.copy()
        self._elapsed_s = self.move_s

    def start_motion(self, target: int | None) -> None:
        """Move to basket ``target`` (0-4), or back to the start with None."""
        if target is None:
            goal = START_JOINTS
        else:
            goal = basket_joints(check_int("basket", target, min_value=0, max_value=4))
        self.target_basket = target
        self._from, self._to, self._elapsed_s = self.joints.copy(), np.asarray(goal), 0.0

    def step(self, dt_s: float) -> bool:
        """Advance by ``dt_s``; True while the move is under way."""
        self._elapsed_s = min(self.move_s, self._elapsed_s + dt_s)
        s = self._elapsed_s / self.move_s
        blend = 10 * s**3 - 15 * s**4 + 6 * s**5  # minimum jerk
        self.joints = self._from + blend * (self._to - self._from)
        return self._elapsed_s < self.move_s

    def halt(self) -> None:
        """Stop where the arm is."""
        self._from = self._to = self.joints.copy()
        self._elapsed_s = self.move_s
