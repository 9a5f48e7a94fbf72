"""A HER replay buffer that draws part of each batch from episodes in which the ball moved.

Issue 23's fourth ablation. While DDPG+HER explores PrecisionBall at stage 3, 4-6 % of
its episodes move the red ball at all; in the rest the achieved goal (the ball's centre)
never changes, and hindsight relabelling can only teach that a ball left alone stays
where it is. Zhao and Tresp (2018, "Energy-based hindsight experience prioritization",
CoRL) draw the episodes in which the object gained the most energy more often; this
buffer keeps the binary version of that: an episode *moved* the ball when its achieved
goal came more than :data:`MOVED_TOL_M` from where it started, and a fixed share of
every batch (``moved_batch_fraction``) is drawn uniformly from the transitions of such
episodes, the rest uniformly from all, as Stable-Baselines3's buffer does. With no such
episode yet, the whole batch is drawn from all.

No maintained library prioritises HER's episodes (SB3 and sb3-contrib have uniform
replay only), so the sampling is written here: :meth:`BallMovedReplayBuffer.sample`
replaces the index draw of SB3 2.9's ``HerReplayBuffer.sample`` and keeps the rest of it
(the split into real and relabelled transitions and their concatenation) as SB3 has it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.type_aliases import DictReplayBufferSamples

from neurocoach._validate import check_fraction

__all__ = ["MOVED_TOL_M", "BallMovedReplayBuffer"]

#: How far the achieved goal (stages 2-3: the red ball's centre) must come from its start
#: for an episode to have moved the ball, m. A resting ball settles within 1e-3 m of its
#: start (tests/test_seed002_prioritised.py measures it); one struck moves decimetres.
MOVED_TOL_M = 0.01


class BallMovedReplayBuffer(HerReplayBuffer):
    """SB3's ``HerReplayBuffer``, with a share of each batch from ball-moving episodes.

    Parameters
    ----------
    *args
        Passed to ``HerReplayBuffer``.
    moved_batch_fraction : float
        Share of every batch drawn from episodes that moved the ball, [0, 1]; 0 samples
        as ``HerReplayBuffer`` does.
    **kwargs
        Passed to ``HerReplayBuffer``.

    Attributes
    ----------
    episode_moved : ndarray of bool, shape (buffer_size, n_envs)
        Per stored transition: did its episode move the ball (set when it ends).
    n_episodes, n_moved_episodes : int
        Episodes ended in the buffer so far (overwritten ones included), and how many of
        them moved the ball.
    """

    def __init__(self, *args, moved_batch_fraction: float = 0.5, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.moved_batch_fraction = check_fraction("moved_batch_fraction",
                                                   moved_batch_fraction)
        self.episode_moved = np.zeros((self.buffer_size, self.n_envs), dtype=bool)
        self.n_episodes = 0
        self.n_moved_episodes = 0

    def _compute_episode_length(self, env_idx: int) -> None:
        start, end = int(self._current_ep_start[env_idx]), int(self.pos)
        if end < start:
            end += self.buffer_size
        rows = np.arange(start, end) % self.buffer_size
        first = self.observations["achieved_goal"][start, env_idx]
        reached = self.next_observations["achieved_goal"][rows, env_idx]
        moved = bool(np.linalg.norm(reached - first, axis=-1).max() > MOVED_TOL_M)
        self.episode_moved[rows, env_idx] = moved
        self.n_episodes += 1
        self.n_moved_episodes += int(moved)
        super()._compute_episode_length(env_idx)

    def _indices(self, batch_size: int) -> np.ndarray:
        """Flat indices into ``(buffer_size, n_envs)`` of one batch's transitions."""
        is_valid = self.ep_length > 0
        if not np.any(is_valid):
            raise RuntimeError("Unable to sample before the end of the first episode: "
                               "learning_starts must exceed an episode's steps.")
        valid = np.flatnonzero(is_valid)
        moved = np.flatnonzero(is_valid & self.episode_moved)
        n_moved = int(round(self.moved_batch_fraction * batch_size)) if moved.size else 0
        # numpy's global generator, as SB3's sampling (seeded by the model's seed)
        if n_moved == 0:
            return np.random.choice(valid, size=batch_size, replace=True)  # SB3's draw
        drawn = np.concatenate([np.random.choice(moved, size=n_moved, replace=True),
                                np.random.choice(valid, size=batch_size - n_moved,
                                                 replace=True)])
        return np.random.permutation(drawn)  # both kinds among real and relabelled

    def sample(self, batch_size: int, env=None) -> DictReplayBufferSamples:
        """A batch of ``batch_size`` transitions (see the module docstring).

        Parameters
        ----------
        batch_size : int
        env : VecNormalize, optional
            Normalises the observations and rewards, as in SB3.
        """
        batch_indices, env_indices = np.unravel_index(self._indices(batch_size),
                                                      self.ep_length.shape)
        n_virtual = int(self.her_ratio * batch_size)
        virtual_batch, real_batch = np.split(batch_indices, [n_virtual])
        virtual_env, real_env = np.split(env_indices, [n_virtual])
        real = self._get_real_samples(real_batch, real_env, env)
        virtual = self._get_virtual_samples(virtual_batch, virtual_env, env)

        def joined(a: dict[str, Any], b: dict[str, Any]) -> dict[str, th.Tensor]:
            return {key: th.cat((a[key], b[key])) for key in b}

        return DictReplayBufferSamples(
            observations=joined(real.observations, virtual.observations),
            actions=th.cat((real.actions, virtual.actions)),
            next_observations=joined(real.next_observations, virtual.next_observations),
            dones=th.cat((real.dones, virtual.dones)),
            rewards=th.cat((real.rewards, virtual.rewards)))
