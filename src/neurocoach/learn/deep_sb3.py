"""Deep RL baselines: Stable-Baselines3 / sb3-contrib agents on the comparison's trials.

Each run of the comparison gives one agent the 36 states of the ring-throw game as a
vectorised environment of 36 one-step :class:`~neurocoach.learn.deep_bandit.ThrowBanditEnv`
(env ``s`` always at state ``s``), so one step of the vectorised env is trial ``t`` of
every state, and after ``b`` steps the agent has had exactly ``b`` trials per state,
the budget every other learner gets. Each env's reward is the reward model's reward of
the decoded outcome of that state's next throw, drawn by
:func:`~neurocoach.learn.compare.run_learners`'s trial feed from the same tapes keyed by
(run, state, action, t), through the same channel. The *plan* after ``b`` trials is the
deterministic policy's action per state (the greedy action for DQN / QR-DQN), taken
once every update that the first ``b`` trials allow has been made.

Algorithms (:data:`ALGORITHMS`) and their action spaces (see :mod:`deep_bandit`):

========= ==================== ==============================================
name      action               library
========= ==================== ==============================================
``ppo``   MultiDiscrete heads  ``stable_baselines3.PPO``
``a2c``   MultiDiscrete heads  ``stable_baselines3.A2C``
``sac``   Box, snapped to grid ``stable_baselines3.SAC``
``td3``   Box, snapped to grid ``stable_baselines3.TD3``
``dqn``   Discrete(210)        ``stable_baselines3.DQN``
``qrdqn`` Discrete(210)        ``sb3_contrib.QRDQN``
========= ==================== ==============================================

Hyper-parameters are the libraries' defaults, changed only where the problem's shape
forces it, fixed before any run (not tuned):

* on-policy (PPO, A2C): ``n_steps=1`` (a rollout is one trial of every state, so a plan
  can be scored after any budget), PPO ``batch_size=36`` (the whole rollout);
* off-policy (SAC, TD3, DQN, QR-DQN): one update round per trial of every state
  (``train_freq=1``) of :data:`GRADIENT_STEPS` gradient steps, a replay buffer that
  holds every trial, TD3's Gaussian action noise 0.1 (SB3 has none by default; the TD3
  paper uses 0.1); DQN / QR-DQN explore with a constant epsilon 0.1 (the tabular
  Q-learning's), since SB3's schedules are fractions of the total steps and would make
  the behaviour at budget 10 depend on the largest budget;
* every episode is one throw, so the discount never acts (the target is the reward).

A prior to read the rows against: SAC's and TD3's actors start near an output of 0, the
centre of the box, which snaps to the grid's middle levels; on the ring-throw grid that
is the aimed throw with no aim offset at 40 or 50 degrees (the elevation's six levels
put the centre between them), itself near the oracle's. PPO's and
A2C's heads start near uniform (their deterministic plan is then arbitrary), and DQN's
Q-values near 0.

Rewards: ``"raw"`` (the decoded bit) or ``"surrogate"`` (Wang et al.'s unbiased
surrogate, :class:`~neurocoach.learn.noisy_rewards.SurrogateReward`); the posterior
model needs per-cell counts that a network does not keep, and is refused.

Stable-Baselines3 and torch are the ``rl`` extra; they are imported when an agent is
built. Each agent runs with one torch thread (the comparison runs batches in parallel
processes) and is seeded from the learner's keyed stream, so a run is reproducible.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from neurocoach._validate import InputError, check_int, check_option
from neurocoach.learn.deep_bandit import OBSERVATIONS, ThrowBanditEnv, action_index
from neurocoach.learn.noisy_rewards import RawReward, RewardModel

logger = logging.getLogger(__name__)

__all__ = ["ALGORITHMS", "GRADIENT_STEPS", "DeepAlgorithm", "SB3BanditLearner"]

#: Gradient steps of the off-policy agents after each trial of every state.
GRADIENT_STEPS = 8


@dataclass(frozen=True)
class DeepAlgorithm:
    """An SB3 algorithm, the action space it acts in and its keyword arguments."""

    name: str
    module: str
    cls: str
    action: str
    kwargs: dict

    def load(self):
        """The algorithm class (imports the library)."""
        import importlib

        return getattr(importlib.import_module(self.module), self.cls)


_OFF_POLICY = dict(train_freq=1, gradient_steps=GRADIENT_STEPS)
_EPSILON = dict(exploration_initial_eps=0.1, exploration_final_eps=0.1, exploration_fraction=1.0)

ALGORITHMS: dict[str, DeepAlgorithm] = {
    "ppo": DeepAlgorithm("ppo", "stable_baselines3", "PPO", "multidiscrete",
                         dict(n_steps=1, batch_size=36)),
    "a2c": DeepAlgorithm("a2c", "stable_baselines3", "A2C", "multidiscrete", dict(n_steps=1)),
    "sac": DeepAlgorithm("sac", "stable_baselines3", "SAC", "box", dict(_OFF_POLICY)),
    "td3": DeepAlgorithm("td3", "stable_baselines3", "TD3", "box", dict(_OFF_POLICY)),
    "dqn": DeepAlgorithm("dqn", "stable_baselines3", "DQN", "discrete",
                         dict(_OFF_POLICY, **_EPSILON)),
    "qrdqn": DeepAlgorithm("qrdqn", "sb3_contrib", "QRDQN", "discrete",
                           dict(_OFF_POLICY, **_EPSILON)),
}


def _plan_callback(base, budgets: Sequence[int], n_states: int, plan: Callable[[], np.ndarray],
                   out: dict[int, np.ndarray]):
    """An SB3 callback that plans when a rollout starts after ``b`` trials per state.

    In SB3's loops a rollout starts after the previous rollout's training, so the plan
    at ``b`` has learnt from every trial up to ``b`` (the last budget is planned after
    ``learn`` returns).
    """

    class PlanAtBudgets(base):
        def _on_rollout_start(self) -> None:
            trials, rest = divmod(self.model.num_timesteps, n_states)
            if rest == 0 and trials in budgets and trials not in out:
                out[trials] = plan()

        def _on_step(self) -> bool:
            return True

    return PlanAtBudgets()


class SB3BanditLearner:
    """A Stable-Baselines3 agent per run of a batch, trained on the comparison's trials.

    Parameters
    ----------
    n_rows : int
        Rows of the batch (``n_runs * n_states``; row ``i`` is state ``i % n_states`` of
        run ``i // n_states``).
    algorithm : str
        A name of :data:`ALGORITHMS`.
    dims : sequence of int
        Levels of the throw grid's dimensions (elevation, along, left).
    reward : RewardModel, optional
        ``"raw"`` (default) or ``"surrogate"``.
    n_states : int, default 36
    observation : {"features", "onehot"}, default "features"
    net_arch : list of int, optional
        Hidden layers of every network (default: the algorithm's SB3 default).
    torch_threads : int, default 1

    Notes
    -----
    The comparison calls :meth:`drive`; ``drives_itself`` tells it so.
    """

    drives_itself = True

    def __init__(self, n_rows: int, algorithm: str, dims, reward: RewardModel | None = None, *,
                 n_states: int = 36, observation: str = "features",
                 net_arch: Sequence[int] | None = None, torch_threads: int = 1) -> None:
        self.algorithm = ALGORITHMS[check_option("algorithm", algorithm, sorted(ALGORITHMS))]
        self.dims = tuple(int(d) for d in dims)
        self.n_states = check_int("n_states", n_states, min_value=1)
        self.n_rows = check_int("n_rows", n_rows, min_value=1)
        if self.n_rows % self.n_states:
            raise InputError(f"n_rows must be a multiple of n_states={self.n_states}; "
                             f"got {self.n_rows}.")
        reward = RawReward() if reward is None else reward
        if not isinstance(reward, RewardModel) or reward.needs_counts:
            raise InputError(f"reward must be the raw or surrogate reward model; got {reward!r} "
                             "(the posterior needs per-cell counts a network does not keep).")
        self.reward = reward
        self.observation = check_option("observation", observation, OBSERVATIONS)
        self.net_arch = None if net_arch is None else [int(n) for n in net_arch]
        self.torch_threads = check_int("torch_threads", torch_threads, min_value=1)

    def _model(self, env, seed: int, total_trials: int):
        algo = self.algorithm
        kwargs = dict(algo.kwargs)
        if algo.name in ("sac", "td3", "dqn", "qrdqn"):
            kwargs["buffer_size"] = max(total_trials * self.n_states, 1000)
        if algo.name == "td3":
            from stable_baselines3.common.noise import NormalActionNoise

            kwargs["action_noise"] = NormalActionNoise(np.zeros(len(self.dims)),
                                                       0.1 * np.ones(len(self.dims)))
        if self.net_arch is not None:
            kwargs["policy_kwargs"] = dict(net_arch=list(self.net_arch))
        return algo.load()("MlpPolicy", env, seed=seed, verbose=0, device="cpu", **kwargs)

    def drive(self, trial: Callable, budgets: Sequence[int], rng: np.random.Generator
              ) -> dict[int, np.ndarray]:
        """Train one agent per run on ``trial`` and plan after each budget.

        Parameters
        ----------
        trial : callable
            ``trial(rows, actions) -> (observed, used)``, bool arrays of shape (n,).
        budgets : sequence of int
            Trials per state after which to plan.
        rng : numpy.random.Generator
            Seeds the agents (one draw per run).

        Returns
        -------
        dict of int to ndarray of int, shape (n_rows,)
            The planned grid action of every row after each budget.
        """
        import torch
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.logger import Logger
        from stable_baselines3.common.vec_env import DummyVecEnv

        budgets = sorted({check_int("budget", b, min_value=1) for b in budgets})
        plans = {b: np.empty(self.n_rows, dtype=np.int64) for b in budgets}
        threads = torch.get_num_threads()
        torch.set_num_threads(self.torch_threads)
        try:
            for run in range(self.n_rows // self.n_states):
                rows = run * self.n_states + np.arange(self.n_states)
                seed = int(rng.integers(2**31 - 1))
                envs = [self._env_factory(int(s), int(rows[s]), trial)
                        for s in range(self.n_states)]
                env = DummyVecEnv(envs)
                model = self._model(env, seed, budgets[-1])
                model.set_logger(Logger(None, []))  # SB3's default makes a /tmp/SB3-* dir
                obs = np.stack([env.envs[s].unwrapped.observe(s) for s in range(self.n_states)])
                kind = self.algorithm.action

                def plan(model=model, obs=obs, kind=kind):
                    action, _ = model.predict(obs, deterministic=True)
                    return action_index(action, kind, self.dims)

                out: dict[int, np.ndarray] = {}
                callback = _plan_callback(BaseCallback, budgets, self.n_states, plan, out)
                model.learn(total_timesteps=budgets[-1] * self.n_states, callback=callback)
                if model.num_timesteps != budgets[-1] * self.n_states:
                    raise RuntimeError(f"{self.algorithm.name} took {model.num_timesteps} steps; "
                                       f"expected {budgets[-1] * self.n_states}.")
                out[budgets[-1]] = plan()
                for b in budgets:
                    plans[b][rows] = out[b]
                env.close()
        finally:
            torch.set_num_threads(threads)
        return plans

    def _env_factory(self, state: int, row: int, trial: Callable):
        reward_model = self.reward
        rows = np.array([row])

        def outcome(s: int, a: int) -> float:
            observed, used = trial(rows, np.array([a]))
            if not used.all():
                raise RuntimeError("the channel left a trial out; deep learners need every trial.")
            return float(reward_model.rewards(observed, None, None)[0])

        def make():
            return ThrowBanditEnv(self.dims, action=self.algorithm.action,
                                  observation=self.observation, state=state, outcome=outcome)

        return make

    def __repr__(self) -> str:
        return (f"SB3BanditLearner(algorithm={self.algorithm.name!r}, dims={self.dims}, "
                f"reward={self.reward!r}, observation={self.observation!r})")
