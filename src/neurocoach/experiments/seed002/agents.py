"""Seed 002's agents on Stable-Baselines3: Baselines-style DDPG, envs and models.

SB3's DDPG explores with additive action noise only. OpenAI Baselines' HER code,
which seed 002 ran, explores differently and trains with two extra terms;
:class:`BaselinesDDPG` adds the three to SB3's DDPG:

* **exploration** (:func:`baselines_exploration`, Baselines' ``DDPG._get_actions``):
  Gaussian noise of std ``noise_eps`` (fraction of the action bound) is added to the
  policy's action, the sum is clipped to the bounds, and with probability
  ``random_eps`` the whole action is replaced by a uniform random one (the seed's "30 %
  random actions plus noise during training"). Test episodes (``predict``) use neither.
* **action_l2**: the actor's loss gains ``action_l2 * mean(pi(s)^2)`` (actions in
  [-1, 1]).
* **clip_return**: the critic's targets are clipped to ``[-1 / (1 - gamma), 0]`` (the
  range of a -1/0 reward's return; Baselines' ``clip_pos_returns`` and
  ``clip_return``).

:func:`make_vec_env` makes the training environments (optionally with EEG rewards,
:mod:`neurocoach.bci.eeg_reward`); :mod:`~neurocoach.experiments.seed002.models` builds
and loads the study's models.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import DDPG, HerReplayBuffer
from stable_baselines3.common.utils import polyak_update
from torch.nn import functional as F

import neurocoach.world  # noqa: F401  (registers the environments)
from neurocoach._validate import InputError, check_fraction, check_option
from neurocoach.bci.eeg_reward import DecodedOutcomeReward
from neurocoach.experiments.seed002.config import env_kwargs
from neurocoach.experiments.seed002.prioritised import BallMovedReplayBuffer
from neurocoach.world.precision_ball.env import PrecisionBallEnv

logger = logging.getLogger(__name__)

__all__ = ["BaselinesDDPG", "TARGET_UPDATES", "baselines_exploration", "her_kwargs",
           "in_subprocesses", "make_vec_env"]

#: When :class:`BaselinesDDPG` updates its target networks.
TARGET_UPDATES = ("cycle", "step")

def baselines_exploration(actions: np.ndarray, rng: np.random.Generator, random_eps: float,
                          noise_eps: float) -> np.ndarray:
    """Baselines HER's exploratory actions from the policy's actions.

    Parameters
    ----------
    actions : ndarray of shape (n_envs, n_actions)
        The policy's actions, scaled to [-1, 1].
    rng : numpy.random.Generator
    random_eps : float
        Probability of replacing an action by a uniform random one, [0, 1].
    noise_eps : float
        Std of the Gaussian noise, as a fraction of the bound 1, >= 0.

    Returns
    -------
    ndarray of shape (n_envs, n_actions)
        ``clip(a + noise_eps * N(0, 1), -1, 1)``, each row replaced by ``U(-1, 1)`` with
        probability ``random_eps``.
    """
    random_eps = check_fraction("random_eps", random_eps)
    if not np.isfinite(noise_eps) or noise_eps < 0:
        raise InputError(f"noise_eps must be a finite number >= 0; got {noise_eps!r}.")
    a = np.asarray(actions, dtype=np.float64)
    a = np.clip(a + noise_eps * rng.standard_normal(a.shape), -1.0, 1.0)
    replace = rng.random(a.shape[0]) < random_eps
    uniform = rng.uniform(-1.0, 1.0, size=a.shape)
    a[replace] = uniform[replace]
    return a


class BaselinesDDPG(DDPG):
    """SB3 DDPG with Baselines HER's exploration, action_l2 and clip_return.

    Parameters
    ----------
    random_eps, noise_eps : float
        See :func:`baselines_exploration` (0.3 and 0.2 in Baselines).
    action_l2 : float
        Weight of the actor's action penalty (1.0 in Baselines).
    clip_return : float or None
        Targets are clipped to ``[-clip_return, 0]``; None: no clipping.
    explore_seed : int, optional
        Seed of the exploration's own random stream.
    target_update : {"cycle", "step"}
        When the target networks move towards the live ones by ``tau``: ``"cycle"``
        (Baselines HER's ``ddpg.py``: ``update_target_net()`` once per cycle, after its
        ``n_batches`` updates, i.e. once per :meth:`train` call; the study's setting) or
        ``"step"`` (SB3's DDPG: after every gradient step; the default, so that a model
        saved before the setting existed loads as it was trained). ``n_target_updates``
        counts them (pre-training's per-step updates included).
    **kwargs
        Passed to ``stable_baselines3.DDPG``.
    """

    def __init__(self, *args, random_eps: float = 0.3, noise_eps: float = 0.2,
                 action_l2: float = 1.0, clip_return: float | None = None,
                 explore_seed: int | None = None, target_update: str = "step",
                 **kwargs) -> None:
        self.target_update = check_option("target_update", target_update, TARGET_UPDATES)
        self.n_target_updates = 0
        self.random_eps = float(random_eps)
        self.noise_eps = float(noise_eps)
        self.action_l2 = float(action_l2)
        self.clip_return = None if clip_return is None else float(clip_return)
        self.explore_rng = np.random.default_rng(explore_seed)
        super().__init__(*args, **kwargs)

    def _sample_action(self, learning_starts: int, action_noise=None, n_envs: int = 1):
        action, buffer_action = super()._sample_action(learning_starts, None, n_envs)
        if self.num_timesteps < learning_starts:
            return action, buffer_action  # uniform warm-up actions already
        scaled = baselines_exploration(buffer_action, self.explore_rng, self.random_eps,
                                       self.noise_eps).astype(buffer_action.dtype)
        return self.policy.unscale_action(scaled), scaled

    def _update_batch(self, batch_size: int):
        """One update's samples (a ``DictReplayBufferSamples``)."""
        return self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)

    def _extra_actor_loss(self, data, pi: th.Tensor) -> th.Tensor | float:
        """A term added to the actor's loss (none here; see ``DemoDDPG``)."""
        return 0.0

    def _critic_step(self, data) -> float:
        """One gradient step of the critic on ``data``'s TD targets; its loss."""
        discounts = data.discounts if data.discounts is not None else self.gamma
        with th.no_grad():
            noise = data.actions.clone().data.normal_(0, self.target_policy_noise)
            noise = noise.clamp(-self.target_noise_clip, self.target_noise_clip)
            next_actions = (self.actor_target(data.next_observations) + noise).clamp(-1, 1)
            next_q = th.cat(self.critic_target(data.next_observations, next_actions), dim=1)
            next_q, _ = th.min(next_q, dim=1, keepdim=True)
            target_q = data.rewards + (1 - data.dones) * discounts * next_q
            if self.clip_return is not None:
                target_q = target_q.clamp(-self.clip_return, 0.0)
        current = self.critic(data.observations, data.actions)
        critic_loss = sum(F.mse_loss(q, target_q) for q in current)
        self.critic.optimizer.zero_grad()
        critic_loss.backward()
        self.critic.optimizer.step()
        return float(critic_loss.item())

    def _update_targets(self) -> None:
        """Polyak-average the target networks towards the live ones (``tau``)."""
        self.n_target_updates += 1
        polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
        polyak_update(self.actor.parameters(), self.actor_target.parameters(), self.tau)
        polyak_update(self.critic_batch_norm_stats, self.critic_batch_norm_stats_target, 1.0)
        polyak_update(self.actor_batch_norm_stats, self.actor_batch_norm_stats_target, 1.0)

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        # TD3.train (DDPG: one critic, no target noise, no delay) with Baselines'
        # clip_return on the targets and action_l2 on the actor's loss.
        self.policy.set_training_mode(True)
        self._update_learning_rate([self.actor.optimizer, self.critic.optimizer])
        actor_losses, critic_losses = [], []
        for _ in range(gradient_steps):
            self._n_updates += 1
            data = self._update_batch(batch_size)
            critic_losses.append(self._critic_step(data))
            if self._n_updates % self.policy_delay == 0:
                pi = self.actor(data.observations)
                actor_loss = -self.critic.q1_forward(data.observations, pi).mean()
                actor_loss = actor_loss + self.action_l2 * (pi ** 2).mean()
                actor_loss = actor_loss + self._extra_actor_loss(data, pi)
                actor_losses.append(actor_loss.item())
                self.actor.optimizer.zero_grad()
                actor_loss.backward()
                self.actor.optimizer.step()
                if self.target_update == "step":
                    self._update_targets()
        if self.target_update == "cycle" and actor_losses:
            self._update_targets()  # once, after the cycle's updates (Baselines HER)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        if actor_losses:
            self.logger.record("train/actor_loss", float(np.mean(actor_losses)))
        self.logger.record("train/critic_loss", float(np.mean(critic_losses)))




def _make_env_fn(kwargs: dict[str, Any], eeg: dict[str, Any] | None,
                 eeg_seed: np.random.SeedSequence | None):
    from stable_baselines3.common.monitor import Monitor

    def make():
        env = PrecisionBallEnv(**kwargs)
        if eeg is not None:
            env = DecodedOutcomeReward(env, eeg["false_alarm"], eeg["miss"],
                                       reward_model=eeg["reward_model"], seed=eeg_seed)
        return Monitor(env, info_keywords=("is_success",))

    return make


def in_subprocesses(n_envs: int, subproc: bool) -> bool:
    """Whether :func:`make_vec_env` puts ``n_envs`` environments in subprocesses (one
    environment stays in this process)."""
    return bool(subproc) and int(n_envs) > 1


def make_vec_env(stage: int, condition: str, n_envs: int, seed: int,
                 eeg: dict[str, Any] | None = None,
                 eeg_seed: np.random.SeedSequence | None = None, subproc: bool = False,
                 env_options: dict[str, Any] | None = None):
    """Training environments: ``n_envs`` PrecisionBall envs in one SB3 VecEnv.

    Parameters
    ----------
    stage : int
    condition : str
        ``"ball:friction"``.
    n_envs : int
    seed : int
        Env ``i`` is seeded ``seed + i``.
    eeg : dict, optional
        ``false_alarm``, ``miss``, ``reward_model``: train on decoded rewards.
    eeg_seed : numpy.random.SeedSequence, optional
        Spawns one decoder stream per env.
    subproc : bool
        One process per env (``SubprocVecEnv``) instead of ``DummyVecEnv``.
    env_options : dict, optional
        More ``PrecisionBallEnv`` keywords for training (e.g. ``our_penalties``; see
        :func:`~neurocoach.experiments.seed002.config.train_env_options`).
    """
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    kwargs = {**env_kwargs(stage, condition), **(env_options or {})}
    seeds = (eeg_seed.spawn(n_envs) if eeg_seed is not None else [None] * n_envs)
    fns = [_make_env_fn(kwargs, eeg, s) for s in seeds]
    venv = SubprocVecEnv(fns) if in_subprocesses(n_envs, subproc) else DummyVecEnv(fns)
    venv.seed(int(seed))
    return venv


def her_kwargs(settings: dict[str, Any]) -> dict[str, Any]:
    """SB3's keyword arguments for hindsight relabelling with the study's settings
    (with ``moved_batch_fraction``: a
    :class:`~neurocoach.experiments.seed002.prioritised.BallMovedReplayBuffer`)."""
    buffer = {"n_sampled_goal": int(settings["n_sampled_goal"]),
              "goal_selection_strategy": settings["replay_strategy"],
              "copy_info_dict": bool(settings["her_copy_info"])}
    if "moved_batch_fraction" in settings:
        buffer["moved_batch_fraction"] = float(settings["moved_batch_fraction"])
        return {"replay_buffer_class": BallMovedReplayBuffer, "replay_buffer_kwargs": buffer}
    return {"replay_buffer_class": HerReplayBuffer, "replay_buffer_kwargs": buffer}
