"""Learners for seed 001's five-basket task, driven by decoded error classes.

A robot action ``a`` (a basket, 0-4 from the left) makes an observer's decoder emit a
class ``k`` in 0-4: Left-2, Left-1, Correct, Right-1, Right-2 (:data:`CLASS_NAMES`).
Every learner here runs many independent runs at once (vectorised over runs) and stops
each run when it *commits* to a basket by its documented stopping test, or at the
step budget without committing.

* :func:`run_q_learning` -- the seed's Q-learning (one state, epsilon-greedy, rewards
  -1 / -0.5 / +1 for a large / small error / correct class, :data:`CLASS_REWARDS`).
* :func:`run_target_posterior` -- a Bayesian learner over which basket is the target,
  using the calibration confusion made robust (a mixture with a uniform confusion and
  a tempered likelihood), choosing the action of largest expected information gain,
  committing at posterior :attr:`PosteriorConfig.commit_posterior`.

The adaptive learner that learns the transfer confusion online lives in
:mod:`neurocoach.learn.basket_adaptive`.

``decode(actions, rng) -> classes`` is the only contact with the observer: the replay
draws classes from published tables, a simulation from a trained decoder.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from neurocoach._validate import InputError, check_float, check_int, check_option

logger = logging.getLogger(__name__)

__all__ = [
    "CLASS_NAMES",
    "CLASS_REWARDS",
    "EVIDENCE",
    "N_BASKETS",
    "LearnerOutcome",
    "PosteriorConfig",
    "QLearningConfig",
    "check_confusion",
    "robust_likelihood",
    "run_q_learning",
    "run_target_posterior",
]

#: Number of baskets (= actions = decoded classes).
N_BASKETS = 5
#: Decoded classes, in the seed's column order.
CLASS_NAMES = ("Left-2", "Left-1", "Correct", "Right-1", "Right-2")
#: The seed's reward per decoded class: -1 large error, -0.5 small error, +1 correct.
CLASS_REWARDS = np.array([-1.0, -0.5, 1.0, -0.5, -1.0])

#: Evidence a target-posterior learner reads from the decoded class.
EVIDENCE = ("all", "correct")

Decoder = Callable[[np.ndarray, np.random.Generator], np.ndarray]


def check_confusion(name: str, matrix, *, tol: float = 2e-3) -> np.ndarray:
    """Return ``matrix`` as a (5, 5) float array of fractions whose rows sum to one.

    Parameters
    ----------
    name : str
        Parameter name for the error message.
    matrix : array_like, shape (5, 5)
        Rows: true class (or basket); columns: decoded class; fractions.
    tol : float
        Allowed deviation of each row sum from 1.

    Raises
    ------
    InputError
        Wrong shape, negative or non-finite entries, or a row not summing to 1.
    """
    m = np.asarray(matrix, dtype=float)
    if m.shape != (N_BASKETS, N_BASKETS):
        raise InputError(f"{name} must be a 5x5 matrix; got shape {m.shape}.")
    if not np.all(np.isfinite(m)) or np.any(m < 0):
        raise InputError(f"{name} must hold finite non-negative fractions.")
    sums = m.sum(axis=1)
    bad = np.flatnonzero(np.abs(sums - 1.0) > tol)
    if bad.size:
        raise InputError(f"{name}: every row must sum to 1 (fractions); row {int(bad[0])} "
                         f"sums to {sums[bad[0]]:.4f}.")
    return m / sums[:, None]


@dataclass(frozen=True)
class LearnerOutcome:
    """What a batch of runs did.

    Attributes
    ----------
    committed_basket : ndarray of int, shape (n_runs,)
        Basket committed to (0-4), -1 where the run reached the budget uncommitted.
    steps : ndarray of int, shape (n_runs,)
        Actions taken up to and including the commitment (the budget if none).
    trace : ndarray of float, shape (budget, n_runs, 5)
        Per step, the learner's per-action values after the update (Q-values or the
        posterior over targets); NaN after a run has committed.
    """

    committed_basket: np.ndarray
    steps: np.ndarray
    trace: np.ndarray

    def found(self, chosen: int) -> np.ndarray:
        """Boolean (n_runs,): committed to the ``chosen`` basket (0-based)."""
        return self.committed_basket == chosen


def _check_common(n_runs: int, budget: int) -> None:
    check_int("n_runs", n_runs, min_value=1)
    check_int("budget", budget, min_value=1)


def _argmax_random_ties(values: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Row-wise argmax of (n, m) ``values`` with ties broken uniformly at random."""
    best = values.max(axis=1, keepdims=True)
    ties = (values >= best - 1e-12) * rng.random(values.shape)
    return ties.argmax(axis=1)


@dataclass(frozen=True)
class QLearningConfig:
    """Q-learning as the seed ran it, with the settings the seed leaves unstated.

    Attributes
    ----------
    epsilon : float
        Exploration share (the seed's 10 %).
    alpha : float
        Constant learning rate.
    gamma : float
        Discount. The task has one state and every action ends the episode, so 0.
    initial_q : float
        Initial Q-value of every action ("the same Q-function values").
    patience : int
        Stopping test: commit to the greedy action once it has been the greedy action
        for ``patience`` consecutive steps and its Q-value is positive.
    budget : int
        Steps allowed before the run ends uncommitted.
    """

    epsilon: float = 0.1
    alpha: float = 0.1
    gamma: float = 0.0
    initial_q: float = 0.0
    patience: int = 30
    budget: int = 200

    def __post_init__(self) -> None:
        check_float("epsilon", self.epsilon, min_value=0.0, max_value=1.0)
        check_float("alpha", self.alpha, min_value=0.0, max_value=1.0, min_inclusive=False)
        check_float("gamma", self.gamma, min_value=0.0, max_value=1.0, max_inclusive=False)
        check_float("initial_q", self.initial_q)
        check_int("patience", self.patience, min_value=1)
        check_int("budget", self.budget, min_value=1)


def run_q_learning(decode: Decoder, n_runs: int, config: QLearningConfig,
                   rng: np.random.Generator) -> LearnerOutcome:
    """Run ``n_runs`` independent Q-learners on one decoder.

    Parameters
    ----------
    decode : callable
        ``decode(actions (n,), rng) -> classes (n,)`` in 0-4.
    n_runs : int
        Independent runs.
    config : QLearningConfig
    rng : numpy.random.Generator
        Drives exploration, tie-breaking and (through ``decode``) the decoded classes.

    Returns
    -------
    LearnerOutcome
        ``trace`` holds the Q-values (budget, n_runs, 5).
    """
    _check_common(n_runs, config.budget)
    q = np.full((n_runs, N_BASKETS), float(config.initial_q))
    committed = np.full(n_runs, -1)
    steps = np.full(n_runs, config.budget)
    active = np.ones(n_runs, dtype=bool)
    last_greedy = np.full(n_runs, -1)
    streak = np.zeros(n_runs, dtype=int)
    trace = np.full((config.budget, n_runs, N_BASKETS), np.nan)
    rows = np.arange(n_runs)
    for t in range(config.budget):
        greedy = _argmax_random_ties(q, rng)
        explore = rng.random(n_runs) < config.epsilon
        actions = np.where(explore, rng.integers(N_BASKETS, size=n_runs), greedy)
        classes = np.asarray(decode(actions, rng), dtype=int)
        reward = CLASS_REWARDS[classes]
        target = reward + config.gamma * q.max(axis=1)
        update = config.alpha * (target - q[rows, actions])
        q[rows[active], actions[active]] += update[active]
        trace[t, active] = q[active]
        new_greedy = _argmax_random_ties(q, rng)
        streak = np.where(new_greedy == last_greedy, streak + 1, 1)
        last_greedy = new_greedy
        stop = active & (streak >= config.patience) & (q[rows, new_greedy] > 0)
        committed[stop] = new_greedy[stop]
        steps[stop] = t + 1
        active &= ~stop
        if not active.any():
            break
    return LearnerOutcome(committed, steps, trace)


@dataclass(frozen=True)
class PosteriorConfig:
    """The target-posterior learner's settings.

    Attributes
    ----------
    mix_uniform : float
        Weight of a uniform confusion mixed into the calibration confusion, so a
        decoded class the calibration calls rare never rules a target out.
    temper : float
        Power applied to each step's likelihood (< 1 discounts evidence, as fitting
        the calibration task only approximately warrants).
    commit_posterior : float
        Commit once the largest target posterior reaches this.
    budget : int
        Steps allowed before the run ends uncommitted.
    evidence : {"all", "correct"}
        ``"all"`` uses the five decoded classes (error magnitude and side);
        ``"correct"`` collapses them to Correct versus any error, for a decoder whose
        magnitude and side readings may not transfer to the new task.
    """

    mix_uniform: float = 0.25
    temper: float = 0.7
    commit_posterior: float = 0.99
    budget: int = 200
    evidence: str = "all"

    def __post_init__(self) -> None:
        check_option("evidence", self.evidence, EVIDENCE)
        check_float("mix_uniform", self.mix_uniform, min_value=0.0, max_value=1.0,
                    max_inclusive=False)
        check_float("temper", self.temper, min_value=0.0, max_value=1.0, min_inclusive=False)
        check_float("commit_posterior", self.commit_posterior, min_value=0.5, max_value=1.0,
                    max_inclusive=False)
        check_int("budget", self.budget, min_value=1)


def robust_likelihood(calibration, mix_uniform: float) -> np.ndarray:
    """P(decoded class | action, target) from the calibration confusion.

    The error of action ``a`` for target ``t`` is ``a - t`` baskets (positive to the
    right); errors beyond two baskets, which the calibration never showed, are read as
    the two-basket error on the same side (the seed's expectation that a Left-3 error
    is decoded like Left-2). The calibration row is then mixed with a uniform one.

    Parameters
    ----------
    calibration : array_like, shape (5, 5)
        Rows true class Left-2..Right-2, columns decoded class; fractions.
    mix_uniform : float
        Weight of the uniform confusion, in [0, 1).

    Returns
    -------
    ndarray, shape (5, 5, 5)
        ``[action, target, class]``, each last-axis row summing to one.
    """
    c = check_confusion("calibration confusion", calibration)
    mix_uniform = check_float("mix_uniform", mix_uniform, min_value=0.0, max_value=1.0,
                              max_inclusive=False)
    a = np.arange(N_BASKETS)[:, None]
    t = np.arange(N_BASKETS)[None, :]
    rel = np.clip(a - t, -2, 2) + 2
    return (1.0 - mix_uniform) * c[rel] + mix_uniform / N_BASKETS


def _entropy(p: np.ndarray, axis: int = -1) -> np.ndarray:
    return -np.sum(np.where(p > 0, p * np.log(np.where(p > 0, p, 1.0)), 0.0), axis=axis)


def run_target_posterior(decode: Decoder, n_runs: int, calibration, config: PosteriorConfig,
                         rng: np.random.Generator) -> LearnerOutcome:
    """Run ``n_runs`` independent target-posterior learners on one decoder.

    Each step picks the action with the largest expected information gain about the
    target under :func:`robust_likelihood` (ties at random), updates the log posterior
    with ``temper`` times the log likelihood of the decoded class, and commits to the
    most probable basket once its posterior reaches ``commit_posterior``. With
    ``config.evidence == "correct"`` the likelihood and the decoded classes are
    collapsed to Correct versus error first.

    Parameters
    ----------
    decode : callable
        ``decode(actions (n,), rng) -> classes (n,)`` in 0-4.
    n_runs : int
    calibration : array_like, shape (5, 5)
        The calibration confusion (the only knowledge of the decoder used).
    config : PosteriorConfig
    rng : numpy.random.Generator

    Returns
    -------
    LearnerOutcome
        ``trace`` holds the posterior over targets (budget, n_runs, 5).
    """
    _check_common(n_runs, config.budget)
    like = robust_likelihood(calibration, config.mix_uniform)  # (a, t, k)
    if config.evidence == "correct":
        like = np.stack([1.0 - like[:, :, 2], like[:, :, 2]], axis=-1)  # (a, t, error/correct)
    log_like = config.temper * np.log(like)
    log_post = np.full((n_runs, N_BASKETS), -np.log(N_BASKETS))
    committed = np.full(n_runs, -1)
    steps = np.full(n_runs, config.budget)
    active = np.ones(n_runs, dtype=bool)
    trace = np.full((config.budget, n_runs, N_BASKETS), np.nan)
    for t in range(config.budget):
        post = np.exp(log_post - log_post.max(axis=1, keepdims=True))
        post /= post.sum(axis=1, keepdims=True)
        joint = post[:, None, :, None] * like[None]  # (n, a, t, k)
        p_class = joint.sum(axis=2)  # (n, a, k)
        cond = joint / np.maximum(p_class[:, :, None, :], 1e-300)
        expected_h = np.sum(p_class * _entropy(cond, axis=2), axis=2)  # (n, a)
        gain = _entropy(post)[:, None] - expected_h
        actions = _argmax_random_ties(gain, rng)
        classes = np.asarray(decode(actions, rng), dtype=int)
        if config.evidence == "correct":
            classes = (classes == 2).astype(int)
        log_post[active] += log_like[actions[active], :, classes[active]]
        log_post -= log_post.max(axis=1, keepdims=True)
        post = np.exp(log_post)
        post /= post.sum(axis=1, keepdims=True)
        trace[t, active] = post[active]
        best = post.argmax(axis=1)
        stop = active & (post.max(axis=1) >= config.commit_posterior)
        committed[stop] = best[stop]
        steps[stop] = t + 1
        active &= ~stop
        if not active.any():
            break
    return LearnerOutcome(committed, steps, trace)
