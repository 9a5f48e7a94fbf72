"""The yardstick: the best throw physics allows in each state, under the robot's noise.

For every state the oracle searches the three throw parameters the throw grid
discretises -- launch elevation and the aim offsets along and across the line of sight
(:mod:`neurocoach.learn.throw_actions`) -- continuously, for the highest success
probability of the robot's throw under its execution noise, with the box's tilt and pan
drawn within the state's bins. It knows the physics; learners do not.

Search
    Coordinate search with common random numbers: every candidate of a state is thrown
    on the same ``n_search`` boxes and noise draws (stream ``(kind, 0, state)``), so
    candidates differ only by the command. Each sweep tries, for one parameter at a
    time, the current value and three steps either side and keeps the best; sweeps use
    steps of 5 deg / 1 cm / 1 cm, then 1.5 deg / 0.4 cm / 0.4 cm. Success counts are
    flat near the optimum (many commands go in every time at 4 ft), so ties are broken
    by a smooth score, the mean margin by which the ball centre clears the rim
    (``(entry radius - entry offset) / entry radius``, clipped to [-1, 1]), weighted
    1e-3. The search starts from ``start`` (the best grid action, so the oracle is
    never below the grid) and stays within :data:`BOUNDS`.
Measurement
    The chosen command is then measured on ``n_measure`` fresh throws (stream
    ``(kind, 1, state)``), independent of the search, so the search's luck does not
    inflate the yardstick.

Execution noise is the robot's (:data:`~neurocoach.learn.throw_actions.ROBOT_NOISE`):
the planned throws of every learner are scored on the robot, so the oracle is too.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from neurocoach._random import keyed_generator
from neurocoach._validate import InputError, check_int
from neurocoach.learn.throw_actions import (
    ROBOT_NOISE,
    ExecutionNoise,
    command_throws,
    fly,
    state_distance_m,
)
from neurocoach.robot.imitation import ROBOT_ARM
from neurocoach.world.ring_throw import (
    DEFAULT_GEOMETRY,
    N_STATES,
    RingConfiguration,
    draw_configurations,
)

logger = logging.getLogger(__name__)

__all__ = ["BOUNDS", "OracleResult", "physics_oracle"]

#: Search bounds of (elevation rad, along offset m, left offset m).
BOUNDS = np.array([[np.radians(15.0), np.radians(75.0)], [-0.12, 0.12], [-0.09, 0.09]])
_STEPS = (np.array([np.radians(5.0), 0.01, 0.01]), np.array([np.radians(1.5), 0.004, 0.004]))
_HALF_WIDTH = 3


@dataclass(frozen=True)
class OracleResult:
    """The oracle's throw and its success in each state.

    Attributes
    ----------
    parameters : ndarray of shape (n_states, 3)
        Elevation (rad), along offset (m), left offset (m).
    success : ndarray of shape (n_states,)
        Success rate on ``n_measure`` fresh throws.
    search_success : ndarray of shape (n_states,)
        Success rate on the search's own throws (optimistic).
    n_measure : int
    """

    parameters: np.ndarray
    success: np.ndarray
    search_success: np.ndarray
    n_measure: int

    def to_dict(self) -> dict:
        return {
            "elevation_deg": np.degrees(self.parameters[:, 0]).tolist(),
            "along_m": self.parameters[:, 1].tolist(),
            "left_m": self.parameters[:, 2].tolist(),
            "success": self.success.tolist(),
            "search_success": self.search_success.tolist(),
            "mean_success": float(self.success.mean()),
            "n_measure": self.n_measure,
        }


def _throws(states, n, rng_seed, kind, phase):
    boxes, zs = [], []
    for s in states:
        g = keyed_generator(rng_seed, kind, phase, int(s))
        boxes.append(draw_configurations(np.full(n, s), g))
        zs.append(g.standard_normal((n, 10)))
    return boxes, zs


def _score(params, states, boxes, zs, noise, arm, geometry):
    """Success and tie-break score of candidates (n_states, n_cand, 3) on fixed throws."""
    n_states, n_cand, _ = params.shape
    n = len(boxes[0])
    flat = params.reshape(-1, 3)
    q, qdot = command_throws(np.repeat(state_distance_m(states), n_cand), flat[:, 0], flat[:, 1],
                             flat[:, 2], arm=arm, geometry=geometry)
    rep = np.repeat(np.arange(len(flat)), n)
    box = RingConfiguration(
        np.concatenate([np.tile(b.distance_m, n_cand) for b in boxes]),
        np.concatenate([np.tile(b.tilt_rad, n_cand) for b in boxes]),
        np.concatenate([np.tile(b.pan_rad, n_cand) for b in boxes]))
    z = np.concatenate([np.tile(zi, (n_cand, 1)) for zi in zs])
    success, offset = fly(q[rep], qdot[rep], box, z, noise, arm=arm)
    margin = np.clip((geometry.entry_radius_m - offset) / geometry.entry_radius_m, -1.0, 1.0)
    rate = success.reshape(n_states, n_cand, n).mean(axis=2)
    smooth = margin.reshape(n_states, n_cand, n).mean(axis=2)
    return rate, rate + 1e-3 * smooth


def physics_oracle(rng_seed: int, kind: int, *, states=None, start=None,
                   noise: ExecutionNoise = ROBOT_NOISE, n_search: int = 1000,
                   n_measure: int = 4000, arm=ROBOT_ARM,
                   geometry=DEFAULT_GEOMETRY) -> OracleResult:
    """Search the best throw of each state and measure it on fresh throws.

    Parameters
    ----------
    rng_seed, kind : int
        The run's seed and the key of the oracle's streams.
    states : array-like of int, optional
        States to solve (default all 36).
    start : ndarray of shape (n_states, 3), optional
        Starting (elevation rad, along m, left m) per state; default (45 deg, 0, 0).
    noise : ExecutionNoise, default ROBOT_NOISE
    n_search, n_measure : int
        Throws per candidate in the search, and fresh throws of the final command.

    Returns
    -------
    OracleResult
    """
    states = np.arange(N_STATES) if states is None else np.atleast_1d(
        np.asarray(states, dtype=np.int64))
    n_search = check_int("n_search", n_search, min_value=10)
    n_measure = check_int("n_measure", n_measure, min_value=10)
    if start is None:
        current = np.tile([np.radians(45.0), 0.0, 0.0], (len(states), 1))
    else:
        current = np.array(start, dtype=float)
        if current.shape != (len(states), 3):
            raise InputError(f"start must have shape ({len(states)}, 3); got {current.shape}.")
    current = np.clip(current, BOUNDS[:, 0], BOUNDS[:, 1])
    boxes, zs = _throws(states, n_search, rng_seed, kind, 0)
    offsets = np.arange(-_HALF_WIDTH, _HALF_WIDTH + 1)
    best_rate = None
    for steps in _STEPS:
        for coord in range(3):
            cand = np.repeat(current[:, None, :], len(offsets), axis=1)
            cand[:, :, coord] = np.clip(cand[:, :, coord] + offsets * steps[coord],
                                        BOUNDS[coord, 0], BOUNDS[coord, 1])
            rate, score = _score(cand, states, boxes, zs, noise, arm, geometry)
            # ties (after the smooth score) go to the current value (offset 0)
            score = score + 1e-9 * (offsets == 0)
            pick = np.argmax(score, axis=1)
            current = cand[np.arange(len(states)), pick]
            best_rate = rate[np.arange(len(states)), pick]
            logger.debug("oracle coord %d step %g: mean search success %.4f", coord,
                         steps[coord], best_rate.mean())
    fresh_boxes, fresh_z = _throws(states, n_measure, rng_seed, kind, 1)
    measured, _ = _score(current[:, None, :], states, fresh_boxes, fresh_z, noise, arm, geometry)
    return OracleResult(current, measured[:, 0], best_rate, n_measure)
