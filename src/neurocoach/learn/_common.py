"""Pieces every learner shares: batch checks, tie-breaking, sampling rows.

All learners here act on a batch of *distinct* states at once (the comparison steps all
36 states of the ring-throw game together), so an update is a fancy-indexed array
operation with no collisions. States and actions are integer indices.
"""

from __future__ import annotations

import numpy as np

from neurocoach._validate import InputError, check_int
from neurocoach.learn.noisy_rewards import RawReward, RewardModel, check_observed

__all__ = [
    "random_argmax",
    "sample_rows",
    "project_rows",
    "check_distribution",
    "BatchLearner",
]


def random_argmax(values: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
    """Return the index of each row's maximum, ties broken uniformly at random.

    Parameters
    ----------
    values : ndarray of shape (n, m)
    rng : numpy.random.Generator or None
        None breaks ties to the lowest index.

    Returns
    -------
    ndarray of int, shape (n,)
    """
    values = np.asarray(values, dtype=float)
    top = values.max(axis=1, keepdims=True)
    if rng is None:
        return np.argmax(values == top, axis=1)
    key = np.where(values == top, rng.random(values.shape), -1.0)
    return np.argmax(key, axis=1)


def sample_rows(probabilities: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Draw one index per row with the row's probabilities (inverse CDF).

    Parameters
    ----------
    probabilities : ndarray of shape (n, m)
        Non-negative rows; each is normalised by its sum.
    rng : numpy.random.Generator

    Returns
    -------
    ndarray of int, shape (n,)
    """
    n, m = probabilities.shape
    cumulative = np.cumsum(probabilities, axis=1)
    u = rng.random(n)
    if m > 4096:  # long rows: one binary search per row, no extra pass over the row
        index = np.array([np.searchsorted(c, ui * c[-1], side="right")
                          for c, ui in zip(cumulative, u)], dtype=np.int64)
        return np.clip(index, 0, m - 1)
    # one sorted array: row i's normalised cumulative sums shifted by i, so a single
    # binary search finds every row's draw
    shifted = (cumulative / cumulative[:, -1:] + np.arange(n)[:, None]).ravel()
    index = np.searchsorted(shifted, u + np.arange(n), side="right") - np.arange(n) * m
    return np.clip(index, 0, m - 1)


def project_rows(probabilities: np.ndarray) -> np.ndarray:
    """Clip rows at zero and rescale each to sum to one (a uniform row if all clipped)."""
    p = np.maximum(probabilities, 0.0)
    total = p.sum(axis=1, keepdims=True)
    uniform = np.full_like(p, 1.0 / p.shape[1])
    return np.where(total > 0, p / np.where(total > 0, total, 1.0), uniform)


def check_distribution(name: str, probabilities, shape: tuple[int, int]) -> np.ndarray:
    """Return ``probabilities`` as rows of a distribution of ``shape``, else raise."""
    p = np.array(probabilities, dtype=float)
    if p.ndim == 1:
        p = np.broadcast_to(p, shape).copy()
    if p.shape != shape:
        raise InputError(f"{name} must have shape {shape} or ({shape[1]},); got {p.shape}.")
    if not np.all(np.isfinite(p)) or np.any(p < 0):
        raise InputError(f"{name} must hold finite non-negative probabilities.")
    sums = p.sum(axis=1)
    if np.any(np.abs(sums - 1.0) > 1e-9):
        bad = int(np.argmax(np.abs(sums - 1.0)))
        raise InputError(f"each row of {name} must sum to 1; row {bad} sums to {sums[bad]:.12g}.")
    return p



def check_state_batch(states, n_states: int) -> np.ndarray:
    """Return a batch of distinct state indices in ``[0, n_states)`` as int64, shape (n,)."""
    s = np.atleast_1d(np.asarray(states))
    if s.ndim != 1 or s.dtype.kind not in "iu":
        raise InputError(f"states must be a 1-D array of ints; got {states!r}.")
    if s.size and (s.min() < 0 or s.max() >= n_states):
        bad = s[(s < 0) | (s >= n_states)][0]
        raise InputError(f"states must lie in [0, {n_states - 1}]; got {bad}.")
    if s.size > 1 and np.any(np.diff(np.sort(s)) == 0):
        raise InputError("states of one batch must be distinct.")
    return s.astype(np.int64, copy=False)

class BatchLearner:
    """Base of the flat learners: ``n_states`` x ``n_actions`` cells and a reward model.

    Every learner keeps, for each cell, the number of trials ``counts_`` and decoded
    successes ``successes_``, and turns each decoded outcome into a reward with its
    :class:`~neurocoach.learn.noisy_rewards.RewardModel`.

    Parameters
    ----------
    n_states : int
        Number of states (rows).
    n_actions : int
        Number of actions per state (at least 2).
    reward : RewardModel, optional
        How decoded outcomes become rewards and estimates; default
        :class:`~neurocoach.learn.noisy_rewards.RawReward` (seed 000's use of the bit).

    Attributes
    ----------
    counts_, successes_ : ndarray of int32, shape (n_states, n_actions)
        Kept when the learner or its reward model needs them (estimators, the posterior);
        otherwise empty, so an automaton on 2**18 actions holds only its SAPM.
    """

    #: Whether the learner itself needs per-cell counts (estimator learners do).
    needs_counts = True

    def __init__(self, n_states: int, n_actions: int, reward: RewardModel | None = None) -> None:
        self.n_states = check_int("n_states", n_states, min_value=1)
        self.n_actions = check_int("n_actions", n_actions, min_value=2)
        if reward is None:
            reward = RawReward()
        if not isinstance(reward, RewardModel):
            raise InputError(f"reward must be a RewardModel; got {reward!r}.")
        self.reward = reward
        self.keeps_counts = self.needs_counts or reward.needs_counts
        shape = (self.n_states, self.n_actions) if self.keeps_counts else (0, 0)
        self.counts_ = np.zeros(shape, dtype=np.int32)
        self.successes_ = np.zeros(shape, dtype=np.int32)

    # ------------------------------------------------------------------ checks
    def _check_states(self, states) -> np.ndarray:
        return check_state_batch(states, self.n_states)

    def _check_actions(self, actions, n: int) -> np.ndarray:
        a = np.atleast_1d(np.asarray(actions))
        if a.shape != (n,) or not np.issubdtype(a.dtype, np.integer):
            raise InputError(f"actions must be {n} ints; got {actions!r}.")
        if np.any((a < 0) | (a >= self.n_actions)):
            bad = a[(a < 0) | (a >= self.n_actions)][0]
            raise InputError(f"actions must lie in [0, {self.n_actions - 1}]; got {bad}.")
        return a.astype(np.int64)

    def _check_batch(self, states, actions, observed):
        s = self._check_states(states)
        a = self._check_actions(actions, len(s))
        return s, a, check_observed(observed, len(s))

    # ------------------------------------------------------------------ the API
    def select(self, states, rng: np.random.Generator) -> np.ndarray:
        """Choose one action for each of ``states`` (distinct), shape (n,)."""
        raise NotImplementedError

    def update(self, states, actions, observed, rng: np.random.Generator | None = None) -> None:
        """Learn from the decoded outcomes ``observed`` (bool, shape (n,)) of the trials."""
        s, a, obs = self._check_batch(states, actions, observed)
        if self.keeps_counts:
            self.counts_[s, a] += 1
            self.successes_[s, a] += obs
            rewards = self.reward.rewards(obs, self.counts_[s, a], self.successes_[s, a])
        else:
            rewards = self.reward.rewards(obs, None, None)
        self._learn(s, a, np.asarray(rewards, dtype=float), rng)

    def _learn(self, states, actions, rewards, rng) -> None:
        raise NotImplementedError

    def plan(self, rng: np.random.Generator) -> np.ndarray:
        """The action each state would be played with after learning, shape (n_states,)."""
        raise NotImplementedError

    def estimates(self) -> np.ndarray:
        """The reward model's estimate of each cell's success probability, (n_states, n_actions)."""
        return self.reward.mean(self.counts_, self.successes_)

    def _plan_by_estimate(self, rng: np.random.Generator) -> np.ndarray:
        """Highest estimate among tried actions (any action in a state never tried)."""
        est = np.where(self.counts_ > 0, self.estimates(), -np.inf)
        est[~np.any(self.counts_ > 0, axis=1)] = 0.0
        return random_argmax(est, rng)

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(n_states={self.n_states}, n_actions={self.n_actions}, "
                f"reward={self.reward!r})")
