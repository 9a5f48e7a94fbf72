"""Gymnasium environment of the ring-throw game: one throw per episode.

``reset`` places the box in one of the 36 states (chosen by ``options={"state": i}``
or uniformly at random) and draws its continuous tilt and pan within the state's
bins, using only ``self.np_random``. ``step`` takes the ball's release position and
velocity, flies the ball with :func:`neurocoach.world.ring_throw.simulate_throws` and
ends the episode.

Spaces
------
* Observation, ``Box(float32, (3,))``: ``[distance_m, tilt_rad, pan_rad]``, bounded by
  the 4-7 ft distances and the tilt [0, 30) deg and pan [-15, 30) deg bins.
* Action, ``Box(float32, (6,))``: release position (m) then release velocity (m/s),
  world frame (origin at the thrower's standing point, x forward, z up). Bounds
  (:data:`ACTION_LOW`, :data:`ACTION_HIGH`) are what a standing adult can reach and
  produce: the palm of a 1.95 m person reaches at most 1.0 m from the standing point
  horizontally (Winter 2009 segment fractions, trunk turning) and 0.4-2.4 m above the
  floor; release-velocity components are bounded at 15 m/s, well above the 2-6 m/s a
  lob over 4-7 ft needs and about the speed of a hard recreational overarm throw.
  Actions outside the bounds are clipped to them.

Reward 1.0 when the ball enters the box, else 0.0. ``info`` holds ``success``,
``miss_radial_m`` (the paper's horizontal precision), ``state_index``, and the
throw's ``crossing_point_m`` (3,), ``flight_time_s`` and ``entry_offset_m`` (see
:class:`neurocoach.world.ring_throw.ThrowOutcome`).

The action space is in physical units rather than normalised to [-1, 1], so
Gymnasium's checker warns; agents that want a normalised space can wrap the env in
``gymnasium.wrappers.RescaleAction``.
"""

from __future__ import annotations

import logging
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from neurocoach._validate import InputError, check_int
from neurocoach.world.ring_throw import (
    DEFAULT_GEOMETRY,
    DISTANCES_FT,
    FOOT_M,
    N_STATES,
    PAN_BINS_DEG,
    TILT_BINS_DEG,
    RingConfiguration,
    RingThrowGeometry,
    draw_configurations,
    simulate_throws,
)

logger = logging.getLogger(__name__)

__all__ = ["RingThrowEnv", "ACTION_LOW", "ACTION_HIGH", "OBSERVATION_LOW", "OBSERVATION_HIGH"]

#: Lower action bounds: release x, y, z (m), then vx, vy, vz (m/s).
ACTION_LOW = np.array([-1.0, -1.0, 0.4, -15.0, -15.0, -15.0], dtype=np.float32)
#: Upper action bounds: release x, y, z (m), then vx, vy, vz (m/s).
ACTION_HIGH = np.array([1.0, 1.0, 2.4, 15.0, 15.0, 15.0], dtype=np.float32)
#: Lower observation bounds: distance (m), tilt (rad), pan (rad).
OBSERVATION_LOW = np.array(
    [DISTANCES_FT[0] * FOOT_M, np.radians(TILT_BINS_DEG[0][0]), np.radians(PAN_BINS_DEG[0][0])],
    dtype=np.float32,
)
#: Upper observation bounds: distance (m), tilt (rad), pan (rad).
OBSERVATION_HIGH = np.array(
    [DISTANCES_FT[-1] * FOOT_M, np.radians(TILT_BINS_DEG[-1][1]),
     np.radians(PAN_BINS_DEG[-1][1])],
    dtype=np.float32,
)


class RingThrowEnv(gym.Env):
    """Throw a ball through the ring of a pan-tilt box (seed 000); one throw per episode.

    Parameters
    ----------
    geometry : RingThrowGeometry, default DEFAULT_GEOMETRY
        World sizes and physical constants.
    render_mode : None
        No rendering is offered.
    """

    metadata = {"render_modes": []}

    def __init__(
        self, geometry: RingThrowGeometry = DEFAULT_GEOMETRY, render_mode: str | None = None
    ) -> None:
        if render_mode is not None:
            raise InputError(f"render_mode must be None; got {render_mode!r}.")
        self.geometry = geometry
        self.render_mode = render_mode
        self.observation_space = spaces.Box(OBSERVATION_LOW, OBSERVATION_HIGH, dtype=np.float32)
        self.action_space = spaces.Box(ACTION_LOW, ACTION_HIGH, dtype=np.float32)
        self._config: RingConfiguration | None = None
        self._state: int | None = None

    def _observation(self) -> np.ndarray:
        c = self._config
        obs = np.array([c.distance_m[0], c.tilt_rad[0], c.pan_rad[0]], dtype=np.float32)
        return np.clip(obs, OBSERVATION_LOW, OBSERVATION_HIGH)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Place the box; ``options={"state": i}`` picks state ``i`` in [0, 36)."""
        super().reset(seed=seed)
        options = options or {}
        if options.get("state") is not None:
            state = check_int("options['state']", options["state"], min_value=0,
                              max_value=N_STATES - 1)
        else:
            state = int(self.np_random.integers(N_STATES))
        self._state = state
        self._config = draw_configurations(np.array([state]), self.np_random)
        return self._observation(), {"state_index": state}

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Throw: ``action`` = release position (m, 3) then velocity (m/s, 3)."""
        if self._config is None:
            raise RuntimeError("Call reset() before step().")
        action = np.asarray(action, dtype=float)
        if action.shape != (6,) or not np.all(np.isfinite(action)):
            raise InputError(
                f"action must be 6 finite numbers; got shape {action.shape}: {action!r}."
            )
        action = np.clip(action, ACTION_LOW, ACTION_HIGH)
        outcome = simulate_throws(action[None, :3], action[None, 3:], self._config,
                                  self.geometry)
        success = bool(outcome.success[0])
        info = {
            "success": success,
            "miss_radial_m": float(outcome.miss_radial_m[0]),
            "state_index": self._state,
            "crossing_point_m": outcome.crossing_point_m[0],
            "flight_time_s": float(outcome.flight_time_s[0]),
            "entry_offset_m": float(outcome.entry_offset_m[0]),
        }
        return self._observation(), float(success), True, False, info
