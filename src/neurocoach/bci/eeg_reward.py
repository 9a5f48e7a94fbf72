"""Rewards from a simulated observer's decoded error potential, for PrecisionBall agents.

:class:`DecodedOutcomeReward` wraps a goal environment whose sparse reward is 0 on
success and -1 otherwise (PrecisionBall, Fetch). After every action an observer watches
the outcome, and an ErrP decoder with a known confusion reports it through the binary
channel of :mod:`neurocoach.learn.noisy_rewards`:

* ``false_alarm`` ``e+ = P(decoded failure | success)`` (an ErrP after a good step),
* ``miss`` ``e- = P(decoded success | failure)`` (no ErrP after a bad step).

The agent is paid from the decoded outcome instead of the true one:

``reward_model="raw"``
    the decoded bit as the seed's reward: 0 for a decoded success, -1 otherwise;
``reward_model="surrogate"``
    Wang, Liu & Li (2020)'s unbiased surrogate
    (:func:`neurocoach.learn.noisy_rewards.surrogate_rewards`, for rewards 0/1), shifted
    by -1 to the seed's -1/0 scale: ``(1 - e-) / D - 1`` for a decoded success and
    ``-e- / D - 1`` for a decoded failure, ``D = 1 - e+ - e-``; its expectation over the
    channel equals the true -1/0 reward.

The environment's goal-independent penalties (``info["penalty"]``: touching a ball
twice, fouls, leaving the court) are not outcomes an observer judges; they are added
unchanged (``keep_penalty=True``) or dropped.

Why no hindsight relabelling with EEG rewards: HER recomputes a stored step's reward
for goals the agent did not pursue (``compute_reward`` with a substituted goal). No
observer ever saw the robot aim at those goals, so there is no decoded outcome for them;
relabelled rewards would be the simulator's true rewards, which an EEG-taught robot does
not have. Agents trained with this wrapper therefore use plain replay (DDPG) or none
(PPO); :func:`neurocoach.experiments.seed002.agents.build_model` refuses HER with EEG rewards.

Each step's true and decoded outcomes are put in ``info["true_success"]`` and
``info["decoded_success"]``; the true reward in ``info["true_reward"]``.
"""

from __future__ import annotations

import logging
from typing import Any

import gymnasium as gym
import numpy as np

from neurocoach._validate import check_fraction, check_option
from neurocoach.learn.noisy_rewards import decode_outcomes, surrogate_rewards

logger = logging.getLogger(__name__)

__all__ = ["EEG_REWARD_MODELS", "DecodedOutcomeReward", "decoded_step_rewards"]

#: Reward models the wrapper offers.
EEG_REWARD_MODELS = ("raw", "surrogate")


def decoded_step_rewards(decoded_success, false_alarm: float, miss: float,
                         reward_model: str) -> np.ndarray:
    """Step rewards (-1/0 scale) paid for decoded outcomes.

    Parameters
    ----------
    decoded_success : array-like of bool, shape (n,)
        Decoded outcomes (True: success).
    false_alarm, miss : float
        The channel's ``e+`` and ``e-`` (``e+ + e- < 1`` for ``"surrogate"``).
    reward_model : {"raw", "surrogate"}

    Returns
    -------
    ndarray of float, shape (n,)
    """
    check_option("reward_model", reward_model, EEG_REWARD_MODELS)
    decoded = np.asarray(decoded_success, dtype=bool)
    if reward_model == "raw":
        return np.where(decoded, 0.0, -1.0)
    low, high = surrogate_rewards(false_alarm, miss)
    return np.where(decoded, high, low) - 1.0


class DecodedOutcomeReward(gym.Wrapper):
    """Replace a sparse -1/0 reward by an observer's decoded outcome (module docstring).

    Parameters
    ----------
    env : gymnasium.Env
        An environment whose step ``info`` carries ``is_success`` (and optionally
        ``penalty``).
    false_alarm, miss : float
        The decoder's ``e+`` and ``e-``, fractions with ``e+ + e- < 1``.
    reward_model : {"raw", "surrogate"}, default "raw"
    keep_penalty : bool, default True
        Add ``info["penalty"]`` to the decoded reward.
    seed : int or numpy.random.SeedSequence, optional
        Seed of the decoder's own random stream (independent of the env's).
    """

    def __init__(self, env: gym.Env, false_alarm: float, miss: float,
                 reward_model: str = "raw", keep_penalty: bool = True,
                 seed: int | np.random.SeedSequence | None = None) -> None:
        super().__init__(env)
        self.false_alarm = check_fraction("false_alarm", false_alarm)
        self.miss = check_fraction("miss", miss)
        surrogate_rewards(self.false_alarm, self.miss)  # refuses e+ + e- >= 1
        self.reward_model = check_option("reward_model", reward_model, EEG_REWARD_MODELS)
        self.keep_penalty = bool(keep_penalty)
        self._rng = np.random.default_rng(seed)

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        true = bool(info.get("is_success", 0.0))
        decoded = bool(decode_outcomes(np.array([true]), self._rng.random(1),
                                       self.false_alarm, self.miss)[0])
        new = float(decoded_step_rewards(np.array([decoded]), self.false_alarm, self.miss,
                                         self.reward_model)[0])
        if self.keep_penalty:
            new += float(info.get("penalty", 0.0))
        info = dict(info)
        info.update(true_success=true, decoded_success=decoded, true_reward=float(reward))
        return obs, new, terminated, truncated, info
