"""Linear learning automata: reward-inaction (L_R-I) and reward-penalty (L_R-P).

Both act on one probability vector per state (a row of the SAPM), after Narendra &
Thathachar (1989), *Learning Automata: An Introduction*, ch. 4, in their S-model form:
the environment answers the chosen action ``j`` with a reward strength ``beta``
(1 = full reward, 0 = full penalty) and

``"lri"`` (linear reward-inaction)
    ``P <- P + a beta (e_j - P)``: move toward the chosen action in proportion to the
    reward; a penalty changes nothing. Absolutely expedient and epsilon-optimal for a
    small enough ``a`` (Narendra & Thathachar, Thm. 4.1), but it can lock onto a
    suboptimal action early.
``"lrp"`` (linear reward-penalty, L_R-epsilon-P for ``b << a``)
    ``P_j <- P_j + a beta (1 - P_j) - b (1 - beta) P_j`` and, for ``k != j``,
    ``P_k <- P_k - a beta P_k + b (1 - beta) (1 / (m - 1) - P_k)``: a penalty moves
    probability from ``j`` to the other actions evenly. Both lines keep the row sum.

``beta`` is the reward model's per-trial reward (the decoded bit, Wang et al.'s
surrogate, or the posterior mean, see :mod:`neurocoach.learn.noisy_rewards`). A
surrogate reward can lie outside [0, 1]; the step is then taken as written and the row
projected back onto the simplex (clip at zero, rescale), which leaves every step with
``beta`` in [0, 1] unchanged.

Convergence criterion (documented for every automaton here): a state has converged when
its largest probability reaches ``1 - tolerance`` (default 0.05); :meth:`converged`.
Planning is by the highest probability (seed 000, II.D), ties at random.

No maintained library implements these automata; they are written by hand.
"""

from __future__ import annotations

import numpy as np

from neurocoach._validate import check_float, check_option
from neurocoach.learn._common import (
    BatchLearner,
    check_distribution,
    project_rows,
    random_argmax,
    sample_rows,
)
from neurocoach.learn.noisy_rewards import RewardModel

__all__ = ["SCHEMES", "lri_step", "lrp_step", "LinearAutomaton"]

SCHEMES = ("lri", "lrp")


def lri_step(p: np.ndarray, actions: np.ndarray, beta: np.ndarray, a: float) -> np.ndarray:
    """One L_R-I step on each row: ``P + a beta (e_j - P)``, projected onto the simplex.

    Parameters
    ----------
    p : ndarray of shape (n, m)
        Probability rows.
    actions : ndarray of int, shape (n,)
        The chosen action ``j`` of each row.
    beta : ndarray of shape (n,)
        Reward strengths.
    a : float
        Reward step in (0, 1].

    Returns
    -------
    ndarray of shape (n, m)
    """
    step = a * np.asarray(beta, dtype=float)
    out = p * (1.0 - step)[:, None]  # P + a beta (e_j - P) = (1 - a beta) P + a beta e_j
    out[np.arange(len(p)), actions] += step
    if np.any((step < 0) | (step > 1)):  # only a surrogate reward can leave the simplex
        out = project_rows(out)
    return out


def lrp_step(p: np.ndarray, actions: np.ndarray, beta: np.ndarray, a: float,
             b: float) -> np.ndarray:
    """One S-model L_R-P step on each row (see the module docstring), onto the simplex.

    Parameters
    ----------
    p : ndarray of shape (n, m)
    actions : ndarray of int, shape (n,)
    beta : ndarray of shape (n,)
    a, b : float
        Reward and penalty steps in [0, 1].
    """
    m = p.shape[1]
    beta = np.asarray(beta, dtype=float)
    reward, penalty = a * beta, b * (1.0 - beta)
    spread = penalty / (m - 1)
    # P + a beta (e_j - P) + b (1 - beta) ((1 - e_j) / (m - 1) - P), term by term
    out = p * (1.0 - reward - penalty)[:, None] + spread[:, None]
    out[np.arange(len(p)), actions] += reward - spread
    if np.any((beta < 0) | (beta > 1)):
        out = project_rows(out)
    return out


class LinearAutomaton(BatchLearner):
    """L_R-I or L_R-P automata, one per state.

    Parameters
    ----------
    n_states, n_actions : int
        SAPM size.
    scheme : {"lri", "lrp"}, default "lri"
    a : float, default 0.1
        Reward step.
    b : float, default 0.01
        Penalty step (``"lrp"`` only); ``b = a / 10`` makes it L_R-epsilon-P.
    reward : RewardModel, optional
        Default: the decoded bit.
    initial : array-like of shape (n_actions,) or (n_states, n_actions), optional
        Starting probabilities (default uniform, as seed 000).
    tolerance : float, default 0.05
        Convergence criterion: ``max P >= 1 - tolerance``.

    Attributes
    ----------
    probabilities_ : ndarray of shape (n_states, n_actions)
    """

    needs_counts = False

    def __init__(self, n_states: int, n_actions: int, *, scheme: str = "lri", a: float = 0.1,
                 b: float = 0.01, reward: RewardModel | None = None, initial=None,
                 tolerance: float = 0.05) -> None:
        super().__init__(n_states, n_actions, reward)
        self.scheme = check_option("scheme", scheme, SCHEMES)
        self.a = check_float("a", a, min_value=0.0, max_value=1.0, min_inclusive=False)
        self.b = check_float("b", b, min_value=0.0, max_value=1.0)
        self.tolerance = check_float("tolerance", tolerance, min_value=0.0, max_value=1.0)
        shape = (self.n_states, self.n_actions)
        self.probabilities_ = (np.full(shape, 1.0 / self.n_actions) if initial is None
                               else check_distribution("initial", initial, shape))

    def select(self, states, rng: np.random.Generator) -> np.ndarray:
        s = self._check_states(states)
        return sample_rows(self.probabilities_[s], rng)

    def _learn(self, states, actions, rewards, rng) -> None:
        p = self.probabilities_[states]
        if self.scheme == "lri":
            self.probabilities_[states] = lri_step(p, actions, rewards, self.a)
        else:
            self.probabilities_[states] = lrp_step(p, actions, rewards, self.a, self.b)

    def plan(self, rng: np.random.Generator) -> np.ndarray:
        return random_argmax(self.probabilities_, rng)

    def converged(self) -> np.ndarray:
        """Whether each state's largest probability is at least ``1 - tolerance``, (n_states,)."""
        return self.probabilities_.max(axis=1) >= 1.0 - self.tolerance

    def action_probabilities(self) -> np.ndarray:
        """The SAPM, shape (n_states, n_actions)."""
        return self.probabilities_.copy()
