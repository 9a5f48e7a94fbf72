"""DDPG+HER that also learns from the physics oracle's demonstrations (ours, not the seed's).

Nair et al. (2018, "Overcoming exploration in reinforcement learning with
demonstrations", ICRA) add three things to DDPG+HER for tasks where random exploration
seldom moves the object; :class:`DemoDDPG` adds them to :class:`BaselinesDDPG`:

* a **demonstration buffer**: ``demo_episodes`` episodes of the scripted
  :class:`~neurocoach.world.precision_ball.oracle.PhysicsOracle` (which plans each strike
  by simulating it), kept in their own HER buffer, so hindsight relabelling applies to
  them too (:func:`attach_demonstrations`);
* each gradient step trains the critic and the actor on the agent's batch **plus**
  ``demo_batch_size`` demonstration samples;
* a **behaviour-cloning loss** on the demonstration samples, ``bc_weight`` times the
  mean squared action error, kept only where the critic rates the demonstrated action
  above the actor's own (the *Q-filter*), so the policy can outgrow its teacher.

Nair et al.'s resets to demonstration states are not used: every episode starts as the
env's own ``reset`` draws it.

Two options go further than Nair et al. (both off by default):

* ``demo_relabel=False`` keeps the demonstrations in a plain ``DictReplayBuffer``: no
  hindsight goals, so the BC term only ever asks for the demonstrated action under the
  goal it was demonstrated for (with relabelling, four in five demonstration samples
  carry a goal the action was not aimed at);
* :meth:`DemoDDPG.pretrain` first fits the actor to the demonstrations by behaviour
  cloning alone (mean squared action error, no Q-filter) while the critic learns their
  TD targets, as DDPGfD (Vecerik et al. 2017) pre-trains on demonstration data before
  any interaction, so RL starts from the imitating policy and a critic that has seen it.
  Measured at stage 3, the RL that follows undoes the cloning (0.70 test success at step
  0, 0.14 after 30k steps; docs/seed002_study.md). The study's ``bc`` is a ``DemoDDPG``
  that is only pre-trained, without its critic (0.84 over 3 seeds at stage 3 from 4000
  demonstrations, 0.83 before the oracle aimed past the jack; 0.71 from 1000).

Why it exists: with seed 002's settings, DDPG+HER learns stage 1 in a few thousand steps
and stage 2 not at all in 60k. Its test episodes return exactly -80: the gripper never
touches the ball, so hindsight relabels every unmoved ball as a success where it lies.
This was measured with and without the critic clipping, the one-touch penalty, and
exploration after the first touch; docs/seed002_study.md has the numbers. A policy
taught by a planner is imitation plus RL, not RL from scratch, and the results say so
(``algorithm`` ``ddpg_her_demo``).

Written here: SB3 has no demonstration buffer or BC loss, and the ``imitation`` library
(HumanCompatibleAI; BC, DAgger) 1.0.1 pins gymnasium ~0.29 and SB3 ~2.2.1, older than
this project's. The update is
:meth:`BaselinesDDPG.train`'s, with two hooks: the batch gains the demonstration samples
and the actor's loss the BC term.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.type_aliases import DictReplayBufferSamples

from neurocoach._validate import InputError, check_int
from neurocoach.experiments.seed002.agents import BaselinesDDPG
from neurocoach.experiments.seed002.config import env_kwargs
from neurocoach.world.precision_ball.env import PrecisionBallEnv
from neurocoach.world.precision_ball.oracle import PhysicsOracle

logger = logging.getLogger(__name__)

__all__ = ["DemoDDPG", "attach_demonstrations", "play_demonstrations"]

_GOAL_KEYS = ("observation", "achieved_goal", "desired_goal")


class DemoDDPG(BaselinesDDPG):
    """:class:`BaselinesDDPG` with a demonstration buffer and a Q-filtered BC loss.

    Parameters
    ----------
    bc_weight : float
        Weight of the behaviour-cloning term in the actor's loss (>= 0).
    demo_batch_size : int
        Demonstration samples added to each gradient step's batch (>= 1).
    *args, **kwargs
        Passed to :class:`BaselinesDDPG`.

    Notes
    -----
    ``demo_buffer`` is set by :func:`attach_demonstrations` before training and is not
    saved with the model: a resumed run regenerates the same episodes from their seeds.
    """

    def __init__(self, *args, bc_weight: float = 1000.0, demo_batch_size: int = 128,
                 **kwargs) -> None:
        if not np.isfinite(bc_weight) or bc_weight < 0:
            raise InputError(f"bc_weight must be a finite number >= 0; got {bc_weight!r}.")
        self.bc_weight = float(bc_weight)
        self.demo_batch_size = check_int("demo_batch_size", demo_batch_size, min_value=1)
        self.demo_buffer = None
        super().__init__(*args, **kwargs)

    def pretrain(self, gradient_steps: int, batch_size: int | None = None,
                 critic: bool = True, lr_decay: bool = False) -> dict[str, float | None]:
        """Fit the actor to the demonstrations alone, before any interaction.

        Each step clones a batch of demonstration samples (mean squared action error,
        no Q-filter) and, with ``critic``, a TD step of the critic on it; the targets
        follow by Polyak averaging. The batch is drawn from ``demo_buffer`` as attached:
        with hindsight goals when it is a HER buffer (``relabel=True``), so clone from
        an unrelabelled one.

        Parameters
        ----------
        gradient_steps : int
            Steps (>= 0); 0 does nothing.
        batch_size : int, optional
            Demonstration samples per step (default: the model's ``batch_size``).
        critic : bool
            Also train the critic (RL follows); False for a policy that is only ever
            cloned, which halves the cost of a step.
        lr_decay : bool
            Lower the actor's learning rate linearly from its own to 1 % of it over the
            steps (finer fits late on; the rate is restored afterwards).

        Returns
        -------
        dict
            ``steps`` and the last 100 steps' mean ``bc_loss`` and ``critic_loss``
            (None where no step trained it).
        """
        gradient_steps = check_int("pretrain_steps", gradient_steps, min_value=0)
        if self.demo_buffer is None:
            raise InputError("DemoDDPG has no demonstrations: call attach_demonstrations "
                             "before pretrain.")
        n = self.batch_size if batch_size is None else check_int("batch_size", batch_size,
                                                                 min_value=1)
        self.policy.set_training_mode(True)
        bc_losses, critic_losses = [], []
        groups = self.actor.optimizer.param_groups
        lr0 = [g["lr"] for g in groups]
        for i in range(gradient_steps):
            if lr_decay:
                for g, lr in zip(groups, lr0):
                    g["lr"] = lr * max(1.0 - i / gradient_steps, 0.01)
            data = self.demo_buffer.sample(n, env=self._vec_normalize_env)
            if critic:
                critic_losses.append(self._critic_step(data))
            bc = ((self.actor(data.observations) - data.actions) ** 2).sum(dim=1).mean()
            self.actor.optimizer.zero_grad()
            bc.backward()
            self.actor.optimizer.step()
            self._update_targets()
            bc_losses.append(float(bc.item()))
        for g, lr in zip(groups, lr0):
            g["lr"] = lr
        self.policy.set_training_mode(False)
        return {"steps": gradient_steps,
                "bc_loss": float(np.mean(bc_losses[-100:])) if bc_losses else None,
                "critic_loss": float(np.mean(critic_losses[-100:])) if critic_losses else None}

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "demo_buffer"]

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        if self.demo_buffer is None:
            raise InputError("DemoDDPG has no demonstrations: call attach_demonstrations "
                             "before learning.")
        self._kept: list[float] = []
        super().train(gradient_steps, batch_size)
        self.logger.record("train/q_filter_kept", float(np.mean(self._kept)))

    def _update_batch(self, batch_size: int):
        """The agent's samples followed by ``demo_batch_size`` demonstration samples."""
        own = super()._update_batch(batch_size)
        demo = self.demo_buffer.sample(self.demo_batch_size, env=self._vec_normalize_env)
        self._n_own = own.actions.shape[0]

        def cat(a, b):
            return {k: th.cat([a[k], b[k]]) for k in a}

        return DictReplayBufferSamples(
            observations=cat(own.observations, demo.observations),
            actions=th.cat([own.actions, demo.actions]),
            next_observations=cat(own.next_observations, demo.next_observations),
            dones=th.cat([own.dones, demo.dones]),
            rewards=th.cat([own.rewards, demo.rewards]))

    def _extra_actor_loss(self, data, pi: th.Tensor) -> th.Tensor:
        """Q-filtered behaviour cloning on the batch's demonstration samples."""
        n = self._n_own
        obs = {k: v[n:] for k, v in data.observations.items()}
        demo_actions = data.actions[n:]
        with th.no_grad():  # the Q-filter: imitate only where the demo looks better
            better = (self.critic.q1_forward(obs, demo_actions)
                      > self.critic.q1_forward(obs, pi[n:])).float()
        self._kept.append(float(better.mean()))
        bc = (better * ((pi[n:] - demo_actions) ** 2).sum(dim=1, keepdim=True)).mean()
        return self.bc_weight * bc


def _play_oracle_episodes(kwargs: dict[str, Any], seeds: list[int]) -> list[dict[str, Any]]:
    """Play one oracle episode per seed (a worker's share): see :func:`play_demonstrations`."""
    env = PrecisionBallEnv(**kwargs)
    oracle = PhysicsOracle(env)
    episodes = []
    for s in seeds:
        obs, _ = env.reset(seed=int(s))
        plan = oracle.plan()
        seen, nxt, acts, rews, dones, infos = [obs], [], [], [], [], []
        while True:
            action = np.asarray(plan.action(env), dtype=np.float32)
            obs, r, term, trunc, info = env.step(action)
            acts.append(action)
            nxt.append(obs)
            rews.append(r)
            dones.append(term or trunc)
            infos.append(dict(info, **{"TimeLimit.truncated": bool(trunc and not term)}))
            if term or trunc:
                break
            seen.append(obs)
        episodes.append({
            "obs": {k: np.stack([o[k] for o in seen]) for k in seen[0]},
            "next_obs": {k: np.stack([o[k] for o in nxt]) for k in seen[0]},
            "actions": np.stack(acts), "rewards": np.asarray(rews, dtype=np.float32),
            "dones": np.asarray(dones), "infos": infos,
            "success": bool(infos[-1]["is_success"]) and bool(term),
            "shot": oracle.last_shot})
    env.close()
    return episodes


def play_demonstrations(stage: int, condition: str, n_episodes: int, seed: int,
                        n_workers: int = 1, env_options: dict[str, Any] | None = None
                        ) -> list[dict[str, Any]]:
    """``n_episodes`` oracle episodes, planned in ``n_workers`` processes.

    Parameters
    ----------
    stage : int
        PrecisionBall stage (1-3).
    condition : str
        ``"ball:friction"``.
    n_episodes : int
        Episodes (>= 1).
    seed : int
        Episode ``j`` resets with the ``j``-th seed drawn from this one: the same seed
        gives the same episodes whatever ``n_workers`` is.
    n_workers : int
        Processes (>= 1); 1 plays them here.
    env_options : dict, optional
        More ``PrecisionBallEnv`` keyword arguments (``observe_opponents``); they
        change what is observed, not the episodes.

    Returns
    -------
    list of dict
        In seed order. Per episode of T actions: ``obs`` and ``next_obs`` (dicts of
        (T, ...) arrays, one per observation key), ``actions`` (T, 3) float32,
        ``rewards`` (T,) float32, ``dones`` (T,) bool, ``infos`` (T step infos),
        ``success`` (bool) and ``shot`` (the strike's aim in rad and size,
        :attr:`PhysicsOracle.last_shot`; None at stage 1).
    """
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context

    n_episodes = check_int("demo_episodes", n_episodes, min_value=1)
    n_workers = check_int("n_workers", n_workers, min_value=1)
    kwargs = {**env_kwargs(stage, condition), **(env_options or {})}
    seeds = [int(s) for s in np.random.SeedSequence(seed).generate_state(n_episodes)]
    if n_workers == 1:
        return _play_oracle_episodes(kwargs, seeds)
    # small chunks balance the workers (an episode takes 0.1-1.5 s to plan); forkserver
    # workers start clean instead of inheriting the trainer's torch threads
    chunks = [seeds[i:i + 10] for i in range(0, n_episodes, 10)]
    with ProcessPoolExecutor(max_workers=min(n_workers, len(chunks)),
                             mp_context=get_context("forkserver")) as pool:
        parts = pool.map(_play_oracle_episodes, [kwargs] * len(chunks), chunks)
        return [episode for part in parts for episode in part]


def attach_demonstrations(model: DemoDDPG, stage: int, condition: str, n_episodes: int,
                          seed: int, *, update_normalizer: bool = True,
                          relabel: bool = True, n_workers: int = 1) -> dict[str, Any]:
    """Play ``n_episodes`` oracle episodes into a new demonstration buffer on ``model``.

    Parameters
    ----------
    model : DemoDDPG
        Its env's spaces and HER settings are reused.
    stage : int
        PrecisionBall stage (1-3).
    condition : str
        ``"ball:friction"``.
    n_episodes : int
        Completed demonstration episodes (>= 1).
    seed : int
        Episode ``j`` resets with the ``j``-th seed drawn from this one: the same seed
        gives the same demonstrations.
    update_normalizer : bool
        Let the model's ``VecNormalize`` statistics see the demonstrations' observations
        (a fresh run; a resumed one has loaded statistics that already did).
    relabel : bool
        A ``HerReplayBuffer`` with the model's HER settings (True), or a plain
        ``DictReplayBuffer`` whose samples keep the demonstrated goals (False).
    n_workers : int
        Processes that plan the episodes (the oracle's simulated strikes take most of
        the time: about 0.5 s an episode at stage 3 on one core).

    Returns
    -------
    dict
        ``episodes``, ``transitions`` and the oracle's ``success`` share on them.
    """
    from stable_baselines3 import HerReplayBuffer
    from stable_baselines3.common.buffers import DictReplayBuffer

    episodes = play_demonstrations(stage, condition, n_episodes, seed, n_workers)
    venv = model.get_env()
    rb = model.replay_buffer
    # one env slot: the episodes are added one after the other; one spare row keeps the
    # buffer from counting as full (a full buffer wraps its write position to 0)
    transitions = sum(len(e["actions"]) for e in episodes)
    size = transitions + 1
    if relabel:
        buffer = HerReplayBuffer(
            size, venv.observation_space, venv.action_space, env=venv, device="cpu",
            n_envs=1, n_sampled_goal=rb.n_sampled_goal,
            goal_selection_strategy=rb.goal_selection_strategy,
            copy_info_dict=rb.copy_info_dict)
    else:
        buffer = DictReplayBuffer(size, venv.observation_space, venv.action_space,
                                  device="cpu", n_envs=1)
    norm = model.get_vec_normalize_env()
    for e in episodes:
        if norm is not None and update_normalizer:
            for k in _GOAL_KEYS:
                norm.obs_rms[k].update(e["obs"][k])
        for t in range(len(e["actions"])):
            buffer.add({k: v[t:t + 1] for k, v in e["obs"].items()},
                       {k: v[t:t + 1] for k, v in e["next_obs"].items()},
                       e["actions"][t:t + 1], e["rewards"][t:t + 1], e["dones"][t:t + 1],
                       [e["infos"][t]])
    model.demo_buffer = buffer
    out = {"episodes": len(episodes), "transitions": transitions,
           "success": float(np.mean([e["success"] for e in episodes]))}
    logger.info("demonstrations for stage %d (%s): %s", stage, condition, out)
    return out
