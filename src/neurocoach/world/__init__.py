"""Worlds the robot and the people act in, as physics functions and Gymnasium envs.

Importing this package registers the environments (:func:`register_envs`), so
``gymnasium.make("neurocoach/RingThrow-v0")`` works after ``import neurocoach.world``.
"""

from __future__ import annotations

import gymnasium

__all__ = ["RING_THROW_ID", "register_envs"]

#: Gymnasium id of the ring-throw game (seed 000), version 0.
RING_THROW_ID = "neurocoach/RingThrow-v0"


def register_envs() -> None:
    """Register neurocoach's environments with Gymnasium; calling it again does nothing."""
    if RING_THROW_ID not in gymnasium.registry:
        gymnasium.register(
            id=RING_THROW_ID,
            entry_point="neurocoach.world.ring_throw_env:RingThrowEnv",
        )


register_envs()
