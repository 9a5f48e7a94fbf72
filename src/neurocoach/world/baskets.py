"""Gymnasium environment of seed 001's virtual robot and its five baskets.

A 2-DoF arm seen from above (the seed's Fig. 1): a revolute base joint at the origin
turns the whole arm, a prismatic joint lengthens it. Five baskets stand in a row in
front of the robot; action ``i`` (0-4, from the left) moves the gripper instantly from
the start position to basket ``i``, as in the seed's protocol. Each episode has a
target basket (``options={"target": i}`` or uniform at random, using only
``self.np_random``), which the robot does not observe.

Spaces
------
* Observation, ``Box(float32, (2,))``: the joint positions after the move, base angle
  (rad, counter-clockwise from straight ahead, so left is positive)
  and arm extension (m), bounded by :data:`OBSERVATION_LOW` / :data:`OBSERVATION_HIGH`.
* Action, ``Discrete(5)``: the basket to reach.

Reward is the seed's, from the true error: +1 for the target, -0.5 for a neighbour
(small error), -1 for anything further (large error). ``info`` holds ``target``,
``basket``, ``error_baskets`` (signed, positive to the right of the target) and
``error_class`` (Left-2..Right-2 index, errors beyond two baskets clipped to Left-2 /
Right-2). Episodes never terminate; the registration truncates them at 200 steps.
``render_mode="rgb_array"`` draws the scene with matplotlib (Agg).
"""

from __future__ import annotations

import logging
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from neurocoach._validate import InputError, check_int

logger = logging.getLogger(__name__)

__all__ = ["BasketsEnv", "BASKET_RADIUS_M", "BASKET_XY_M", "START_EXTENSION_M",
           "OBSERVATION_LOW", "OBSERVATION_HIGH", "basket_joints"]

#: Basket centres (m), robot frame: x to the right, y straight ahead; (5, 2), left first.
BASKET_XY_M = np.array([[-0.50, 0.55], [-0.25, 0.65], [0.0, 0.70], [0.25, 0.65],
                        [0.50, 0.55]])
#: Extension of the arm at the start position (pointing straight ahead).
START_EXTENSION_M = 0.25
#: Lower observation bounds: base angle (rad), extension (m).
OBSERVATION_LOW = np.array([-np.pi / 2, 0.0], dtype=np.float32)
#: Upper observation bounds: base angle (rad), extension (m).
OBSERVATION_HIGH = np.array([np.pi / 2, 1.0], dtype=np.float32)
#: Radius of a basket (m).
BASKET_RADIUS_M = 0.08


def basket_joints(basket: int) -> np.ndarray:
    """Joint positions ``[angle_rad, extension_m]`` (2,) that put the gripper on ``basket``.

    The angle is counter-clockwise from straight ahead, so left baskets have positive
    angles.
    """
    basket = check_int("basket", basket, min_value=0, max_value=4)
    x, y = BASKET_XY_M[basket]
    return np.array([np.arctan2(-x, y), np.hypot(x, y)])


def _error_class(error: int) -> int:
    return int(np.clip(error, -2, 2) + 2)


class BasketsEnv(gym.Env):
    """Seed 001's reaching task: move the gripper to one of five baskets.

    Parameters
    ----------
    render_mode : {None, "rgb_array"}
        ``"rgb_array"`` makes :meth:`render` return a (480, 640, 3) uint8 frame.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(self, render_mode: str | None = None) -> None:
        if render_mode not in (None, "rgb_array"):
            raise InputError(f"render_mode must be None or 'rgb_array'; got {render_mode!r}.")
        self.render_mode = render_mode
        self.observation_space = spaces.Box(OBSERVATION_LOW, OBSERVATION_HIGH, dtype=np.float32)
        self.action_space = spaces.Discrete(5)
        self._target: int | None = None
        self._joints = np.array([0.0, START_EXTENSION_M])
        self._last_basket: int | None = None

    def _observation(self) -> np.ndarray:
        return np.clip(self._joints, OBSERVATION_LOW, OBSERVATION_HIGH).astype(np.float32)

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Put the arm at the start; ``options={"target": i}`` picks the target in 0-4."""
        super().reset(seed=seed)
        options = options or {}
        if options.get("target") is not None:
            target = check_int("options['target']", options["target"], min_value=0, max_value=4)
        else:
            target = int(self.np_random.integers(5))
        self._target = target
        self._joints = np.array([0.0, START_EXTENSION_M])
        self._last_basket = None
        return self._observation(), {"target": target}

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Move the gripper to basket ``action`` (0-4 from the left)."""
        if self._target is None:
            raise RuntimeError("Call reset() before step().")
        if not self.action_space.contains(action):
            raise InputError(f"action must be a basket index 0-4; got {action!r}.")
        basket = int(action)
        self._joints = basket_joints(basket)
        self._last_basket = basket
        error = basket - self._target
        reward = 1.0 if error == 0 else (-0.5 if abs(error) == 1 else -1.0)
        info = {"target": self._target, "basket": basket, "error_baskets": error,
                "error_class": _error_class(error)}
        return self._observation(), reward, False, False, info

    def render(self) -> np.ndarray | None:
        """The top view of the seed's Fig. 1 as an RGB frame (480, 640, 3), or None."""
        if self.render_mode != "rgb_array":
            return None
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.patches import Circle, Rectangle

        fig = Figure(figsize=(6.4, 4.8), dpi=100)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_axes([0, 0, 1, 1])
        ax.set_xlim(-0.8, 0.8)
        ax.set_ylim(-0.2, 1.0)
        ax.set_aspect("equal")
        ax.axis("off")
        ax.add_patch(Rectangle((-0.8, -0.2), 1.6, 1.2, color="#f2f2f2", zorder=0))
        for i, (x, y) in enumerate(BASKET_XY_M):
            hit = self._last_basket == i
            ax.add_patch(Circle((x, y), BASKET_RADIUS_M, facecolor="#d9a441" if hit else
                                "#8c6d3f", edgecolor="black", lw=1.5, zorder=1))
            ax.text(x, y - 0.13, str(i + 1), ha="center", va="top", fontsize=12)
        angle, ext = self._joints
        tip = np.array([-np.sin(angle), np.cos(angle)]) * ext
        ax.add_patch(Circle((0, 0), 0.07, color="#404040", zorder=2))
        ax.plot([0, tip[0]], [0, tip[1]], color="#2b5d9c", lw=10, solid_capstyle="butt",
                zorder=3)
        ax.plot([0, tip[0] * 0.4], [0, tip[1] * 0.4], color="#5b8bd0", lw=14,
                solid_capstyle="butt", zorder=3)
        ax.add_patch(Circle(tip, 0.035, color="#c03030", zorder=4))
        canvas.draw()
        frame = np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
        return frame
