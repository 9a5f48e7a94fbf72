"""The pursuit (estimator) automaton of Thathachar & Sastry (1986).

"Estimator algorithms for learning automata", Proc. Platinum Jubilee Conf. on Systems
and Signal Processing, IISc Bangalore; Thathachar & Sastry (2004), *Networks of Learning
Automata*, sec. 1.5. Besides its probability vector, the automaton keeps an estimate
``d_hat`` of every action's success probability and, after each trial, moves the vector
toward the action that is best *by the estimates*, whatever the trial's outcome::

    M = argmax_a d_hat(a)          (ties at random)
    P <- (1 - rate) P + rate e_M

The estimates are the reward model's (:mod:`neurocoach.learn.noisy_rewards`): the decoded
success rate under a Beta(1, 1) prior (``"raw"``), the mean surrogate reward, or the
noisy-channel posterior mean, so the same automaton takes either noise correction. An
untried action is estimated by the model's prior mean (0.5), which makes the automaton
optimistic about actions it has not tried yet. Convergence criterion as for the linear
automata: ``max P >= 1 - tolerance``. Planning is by the highest probability.
"""

from __future__ import annotations

import numpy as np

from neurocoach._validate import check_float
from neurocoach.learn._common import BatchLearner, random_argmax, sample_rows
from neurocoach.learn.noisy_rewards import RewardModel

__all__ = ["PursuitAutomaton"]


class PursuitAutomaton(BatchLearner):
    """Continuous pursuit automata, one per state.

    Parameters
    ----------
    n_states, n_actions : int
        SAPM size.
    rate : float, default 0.1
        Step toward the estimated best action, in (0, 1].
    reward : RewardModel, optional
        Source of the estimates ``d_hat``; default the decoded bit.
    tolerance : float, default 0.05
        Convergence criterion: ``max P >= 1 - tolerance``.

    Attributes
    ----------
    probabilities_ : ndarray of shape (n_states, n_actions)
    """

    def __init__(self, n_states: int, n_actions: int, *, rate: float = 0.1,
                 reward: RewardModel | None = None, tolerance: float = 0.05) -> None:
        super().__init__(n_states, n_actions, reward)
        self.rate = check_float("rate", rate, min_value=0.0, max_value=1.0, min_inclusive=False)
        self.tolerance = check_float("tolerance", tolerance, min_value=0.0, max_value=1.0)
        self.probabilities_ = np.full((self.n_states, self.n_actions), 1.0 / self.n_actions)

    def select(self, states, rng: np.random.Generator) -> np.ndarray:
        s = self._check_states(states)
        return sample_rows(self.probabilities_[s], rng)

    def _learn(self, states, actions, rewards, rng) -> None:
        est = self.reward.mean(self.counts_[states], self.successes_[states])
        best = random_argmax(est, rng)
        p = (1.0 - self.rate) * self.probabilities_[states]
        p[np.arange(len(states)), best] += self.rate
        self.probabilities_[states] = p

    def plan(self, rng: np.random.Generator) -> np.ndarray:
        return random_argmax(self.probabilities_, rng)

    def converged(self) -> np.ndarray:
        """Whether each state's largest probability is at least ``1 - tolerance``."""
        return self.probabilities_.max(axis=1) >= 1.0 - self.tolerance

    def action_probabilities(self) -> np.ndarray:
        return self.probabilities_.copy()
