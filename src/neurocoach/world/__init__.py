"""Worlds the robot and the people act in, as physics functions and Gymnasium envs.

Importing this package registers the environments (:func:`register_envs`), so
``gymnasium.make("neurocoach/RingThrow-v0")`` works after ``import neurocoach.world``.

Seed 002's PrecisionBall (:mod:`neurocoach.world.precision_ball.env`):
``neurocoach/PrecisionBall-v0`` (stage 3 unless ``stage=`` says otherwise; ``ball=``,
``friction=`` and the other keyword arguments pass through ``gymnasium.make``), the
per-stage ids ``neurocoach/PrecisionBallStage{1,2,3}-v0``, and the four-balls-a-side
game ``neurocoach/PrecisionBallGame-v0`` (:mod:`neurocoach.world.precision_ball.game`).
Seed 001's five-basket robot: ``neurocoach/Baskets-v0`` (truncated at 200 steps).
The PrecisionBall envs truncate themselves at their time limit, so their specs carry
no ``max_episode_steps``.
"""

from __future__ import annotations

import gymnasium

__all__ = [
    "PRECISION_BALL_GAME_ID",
    "PRECISION_BALL_ID",
    "PRECISION_BALL_STAGE_IDS",
    "RING_THROW_ID",
    "BASKETS_ID",
    "register_envs",
]

#: Gymnasium id of the ring-throw game (seed 000), version 0.
RING_THROW_ID = "neurocoach/RingThrow-v0"
#: Gymnasium id of PrecisionBall (seed 002), one throw; stage 3 by default.
PRECISION_BALL_ID = "neurocoach/PrecisionBall-v0"
#: Per-stage PrecisionBall ids: stage -> id.
PRECISION_BALL_STAGE_IDS = {s: f"neurocoach/PrecisionBallStage{s}-v0" for s in (1, 2, 3)}
#: Gymnasium id of the four-balls-a-side PrecisionBall game.
PRECISION_BALL_GAME_ID = "neurocoach/PrecisionBallGame-v0"
#: Gymnasium id of seed 001's five-basket robot (:mod:`neurocoach.world.baskets`).
BASKETS_ID = "neurocoach/Baskets-v0"
_PRECISION_BALL_ENTRY = "neurocoach.world.precision_ball.env:PrecisionBallEnv"


def register_envs() -> None:
    """Register neurocoach's environments with Gymnasium; calling it again does nothing."""
    if RING_THROW_ID not in gymnasium.registry:
        gymnasium.register(
            id=RING_THROW_ID,
            entry_point="neurocoach.world.ring_throw_env:RingThrowEnv",
        )
    if PRECISION_BALL_ID not in gymnasium.registry:
        gymnasium.register(id=PRECISION_BALL_ID, entry_point=_PRECISION_BALL_ENTRY)
    for stage, env_id in PRECISION_BALL_STAGE_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=_PRECISION_BALL_ENTRY,
                               kwargs={"stage": stage})
    if PRECISION_BALL_GAME_ID not in gymnasium.registry:
        gymnasium.register(
            id=PRECISION_BALL_GAME_ID,
            entry_point="neurocoach.world.precision_ball.game:PrecisionBallGameEnv",
        )
    if BASKETS_ID not in gymnasium.registry:
        gymnasium.register(id=BASKETS_ID, entry_point="neurocoach.world.baskets:BasketsEnv",
                           max_episode_steps=200)


register_envs()
