"""Bandit learners per state: UCB1 and Thompson sampling, over any reward model.

Each state of the ring-throw game is a separate multi-armed bandit (a throw does not
change the state), so these are the natural baselines for "which throw wins here".

``UCB1``
    (Auer, Cesa-Bianchi & Fischer 2002, "Finite-time analysis of the multiarmed
    bandit problem", Machine Learning 47.) Try every arm once (in random order), then play
    ``argmax_a mean(a) + c * spread * sqrt(2 ln t / n(a))`` where ``t`` counts the
    state's trials, ``mean`` is the reward model's estimate and ``spread`` the width of
    its per-trial rewards (1 for the decoded bit, ``1 / (1 - e+ - e-)`` for the
    surrogate and the posterior), so the confidence radius is Hoeffding's for the
    rewards actually fed in. With ``"raw"`` this is UCB1 on the decoded bits, up to the
    Beta(1, 1) prior in the mean.
``ThompsonSampling``
    (Thompson 1933; Agrawal & Goyal 2012, "Analysis of Thompson sampling for the
    multi-armed bandit problem", COLT.) Draw each arm's success probability from the
    reward model's posterior and play the largest draw: Beta(1 + k, 1 + n - k) on the
    decoded bits (``"raw"``), the
    noisy-channel posterior (``"posterior"``), or a normal around the mean surrogate
    reward (``"surrogate"``).

Both plan the arm with the highest estimate among the arms tried (any arm in a state
never tried), ties at random.
"""

from __future__ import annotations

import numpy as np

from neurocoach._validate import check_float
from neurocoach.learn._common import BatchLearner, random_argmax
from neurocoach.learn.noisy_rewards import RewardModel

__all__ = ["UCB1", "ThompsonSampling"]


class UCB1(BatchLearner):
    """UCB1 per state.

    Parameters
    ----------
    n_states, n_actions : int
        Table size.
    c : float, default 1.0
        Multiplier of the confidence radius (1 is Auer et al.'s UCB1).
    reward : RewardModel, optional
        Estimates and spread; default the decoded bit.
    """

    def __init__(self, n_states: int, n_actions: int, *, c: float = 1.0,
                 reward: RewardModel | None = None) -> None:
        super().__init__(n_states, n_actions, reward)
        self.c = check_float("c", c, min_value=0.0)

    def index(self, states) -> np.ndarray:
        """UCB1 index of every arm of ``states``, shape (n, n_actions); untried arms +inf."""
        s = self._check_states(states)
        n = self.counts_[s]
        t = np.maximum(n.sum(axis=1, keepdims=True), 1)
        mean = self.reward.mean(n, self.successes_[s])
        radius = self.c * self.reward.spread * np.sqrt(
            2.0 * np.log(t) / np.maximum(n, 1))
        return np.where(n > 0, mean + radius, np.inf)

    def select(self, states, rng: np.random.Generator) -> np.ndarray:
        return random_argmax(self.index(states), rng)

    def _learn(self, states, actions, rewards, rng) -> None:
        pass  # the counts kept by BatchLearner.update are all UCB1 needs

    def plan(self, rng: np.random.Generator | None) -> np.ndarray:
        return self._plan_by_estimate(rng)


class ThompsonSampling(BatchLearner):
    """Thompson sampling per state over the reward model's posterior.

    Parameters
    ----------
    n_states, n_actions : int
        Table size.
    reward : RewardModel, optional
        Posterior draws; default Beta on the decoded bits.
    """

    def select(self, states, rng: np.random.Generator) -> np.ndarray:
        s = self._check_states(states)
        draws = self.reward.sample(self.counts_[s], self.successes_[s], rng)
        return random_argmax(draws, rng)

    def _learn(self, states, actions, rewards, rng) -> None:
        pass  # the posterior is a function of the counts

    def plan(self, rng: np.random.Generator | None) -> np.ndarray:
        return self._plan_by_estimate(rng)
