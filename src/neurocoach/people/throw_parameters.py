"""One throw's continuous parameters, as measured on a person or commanded to a robot."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ThrowParameters:
    """One throw, or a cell's mean: joints (rad, rad/s) and the ball's release (m, m/s)."""

    q: np.ndarray
    qdot: np.ndarray
    release_position_m: np.ndarray
    release_velocity_mps: np.ndarray

    def rotated(self, yaw_rad: float) -> ThrowParameters:
        """The same throw turned by ``yaw_rad`` about the vertical through the thrower.

        A state's pan is a 15-degree bin and every session draws its own angle within
        it; a thrower (or the robot's waist joint, seed 000 II.E) faces the box it
        sees. The library stores throws turned by ``-pan`` (box frame) and the robot
        turns them by the pan of the box in front of it.
        """
        c, s = np.cos(yaw_rad), np.sin(yaw_rad)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        q = np.array(self.q, dtype=float)
        q[0] += yaw_rad  # trunk yaw, about the same vertical axis
        return ThrowParameters(q, np.array(self.qdot, dtype=float),
                               rot @ np.asarray(self.release_position_m, float),
                               rot @ np.asarray(self.release_velocity_mps, float))
