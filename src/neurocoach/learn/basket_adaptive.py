"""A target learner for seed 001 that adapts the decoder's confusion online.

The calibration task of seed 001 always had the *centre* basket as the correct one,
so in the calibration matrix (Tables I-II) the error relative to the target and the
robot's absolute position are the same thing: a decoder trained there may have
learnt either (the seed's own text: the eyes follow the robot). For a new target the
two readings part, and the transfer matrix is not the calibration matrix. This
learner keeps a posterior over hypotheses ``h = (target t, position weight w,
concentration s)``:

* **Mean confusion** of action ``a`` under ``(t, w)``::

      m[a] = w * C[clip(a - t, -2, 2)] + (1 - w) * C[a]

  with ``C`` the calibration rows smoothed as if counted from ``n_calibration`` ERPs
  per class with one pseudo-count per cell (``(n C + 1) / (n + 5)``), so no class
  has zero probability. ``w = 1`` reads the class as the error relative to the
  target (errors beyond two baskets as the two-basket error on the same side),
  ``w = 0`` as the robot's position alone (which says nothing about the target).
  A *null reading* (rows centred on the uniform confusion, the same for every
  target) stands for a decoder that does not transfer at all, so that decoded noise
  keeps the target posterior flat instead of favouring the hypothesis whose rows
  happen to be flattest.
* **Online adaptation**: the true row of action ``a`` is unknown, with a
  ``Dirichlet(s m[a])`` prior; the decoded classes of that action are
  Dirichlet-multinomial, so the predictive probability of class ``k`` after counts
  ``n[a]`` is ``(s m[a, k] + n[a, k]) / (s + N[a])``. Small ``s`` lets the rows move
  far from the calibration; large ``s`` trusts it.
* **Bayesian model averaging**: ``w`` and ``s`` are not chosen but averaged over
  grids with uniform prior weight (:attr:`AdaptiveConfig.position_weights`,
  :attr:`AdaptiveConfig.concentrations`); each hypothesis is scored by its
  marginal likelihood, and the target posterior is the sum over ``(w, s)``.
* **Action choice**: ``"info"`` takes the action of largest expected information
  gain about the target under the averaged predictive; ``"thompson"`` draws a
  target from its posterior and reaches for it.
* **Stopping test**: commit to the most probable target once its marginal
  posterior reaches :attr:`AdaptiveConfig.commit_posterior` (0.99).

Nothing here looks at the matrix the runs are scored on: the calibration matrix is
the only knowledge of the decoder.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from neurocoach._validate import InputError, check_float, check_int, check_option
from neurocoach.learn.basket_learners import (
    N_BASKETS,
    Decoder,
    LearnerOutcome,
    _argmax_random_ties,
    _entropy,
    check_confusion,
)

logger = logging.getLogger(__name__)

__all__ = ["ACTION_RULES", "AdaptiveConfig", "adaptive_hypotheses", "run_target_adaptive"]

#: How the adaptive learner picks its next action.
ACTION_RULES = ("info", "thompson")


@dataclass(frozen=True)
class AdaptiveConfig:
    """Settings of :func:`run_target_adaptive`.

    Attributes
    ----------
    action : {"info", "thompson"}
        Expected information gain about the target, or Thompson sampling over targets.
    position_weights : tuple of float
        Grid of ``w`` (weight of the relative-error reading), each in [0, 1].
    concentrations : tuple of float
        Grid of Dirichlet concentrations ``s`` (pseudo-ERPs per action row), > 0. The
        default is the grid that calibration-only worlds of both seed-001 participants
        preferred (:data:`neurocoach.experiments.seed001.study.CONCENTRATION_GRIDS`): rows
        that move only after hundreds of ERPs beat rows that adapt within tens, whose
        extra freedom dilutes the evidence about the target.
    n_calibration : int
        ERPs per class behind the calibration matrix (the seed's ~120), for the
        one-pseudo-count smoothing.
    null_reading : bool
        Also average over "the decoder says nothing about the target": rows centred
        on the uniform confusion, the same for every target (one hypothesis per
        concentration, with the prior weight of one position weight).
    commit_posterior : float
        Commit once the largest target posterior reaches this.
    budget : int
        Steps allowed before the run ends uncommitted.
    """

    action: str = "info"
    position_weights: tuple[float, ...] = (0.25, 0.5, 0.75, 1.0)
    concentrations: tuple[float, ...] = (100.0, 1000.0, 10000.0)
    n_calibration: int = 120
    null_reading: bool = True
    commit_posterior: float = 0.99
    budget: int = 200

    def __post_init__(self) -> None:
        check_option("action", self.action, ACTION_RULES)
        if not self.position_weights or not self.concentrations:
            raise InputError("position_weights and concentrations must not be empty.")
        for w in self.position_weights:
            check_float("position_weights", w, min_value=0.0, max_value=1.0)
        for s in self.concentrations:
            check_float("concentrations", s, min_value=0.0, min_inclusive=False)
        check_int("n_calibration", self.n_calibration, min_value=1)
        check_float("commit_posterior", self.commit_posterior, min_value=0.5, max_value=1.0,
                    max_inclusive=False)
        check_int("budget", self.budget, min_value=1)


def adaptive_hypotheses(calibration, config: AdaptiveConfig) -> tuple[np.ndarray, np.ndarray]:
    """Mean confusion and concentration of every hypothesis, grouped by target.

    Parameters
    ----------
    calibration : array_like, shape (5, 5)
        Rows true class Left-2..Right-2, columns decoded class; fractions.
    config : AdaptiveConfig

    Returns
    -------
    means : ndarray, shape (5, n_per_target, 5, 5)
        ``[target, (w, s) index, action, class]``; last axis sums to one. With
        ``null_reading`` the last ``len(concentrations)`` indices are the uniform rows.
    conc : ndarray, shape (n_per_target,)
        The concentration ``s`` of each ``(w, s)`` index.
    """
    c = check_confusion("calibration confusion", calibration)
    n = float(config.n_calibration)
    c = (n * c + 1.0) / (n + N_BASKETS)
    a = np.arange(N_BASKETS)
    weights = np.asarray(config.position_weights, dtype=float)
    conc = np.asarray(config.concentrations, dtype=float)
    n_w = weights.size + int(config.null_reading)
    means = np.empty((N_BASKETS, n_w * conc.size, N_BASKETS, N_BASKETS))
    for t in range(N_BASKETS):
        rel = c[np.clip(a - t, -2, 2) + 2]  # (action, class)
        per_w = weights[:, None, None] * rel[None] + (1.0 - weights[:, None, None]) * c[None]
        if config.null_reading:
            per_w = np.concatenate([per_w, np.full((1, N_BASKETS, N_BASKETS), 1 / N_BASKETS)])
        means[t] = np.repeat(per_w, conc.size, axis=0)
    return means, np.tile(conc, n_w)


def run_target_adaptive(decode: Decoder, n_runs: int, calibration, config: AdaptiveConfig,
                        rng: np.random.Generator) -> LearnerOutcome:
    """Run ``n_runs`` independent adaptive target learners on one decoder.

    Parameters
    ----------
    decode : callable
        ``decode(actions (n_runs,), rng) -> classes (n_runs,)`` in 0-4; called once per
        step for every run (classes of runs that have committed are ignored).
    n_runs : int
    calibration : array_like, shape (5, 5)
        The calibration confusion: the only knowledge of the decoder used.
    config : AdaptiveConfig
    rng : numpy.random.Generator
        Drives the action choice (ties, Thompson draws) and, through ``decode``, the
        decoded classes.

    Returns
    -------
    LearnerOutcome
        ``trace`` holds the marginal posterior over targets (budget, n_runs, 5).
    """
    check_int("n_runs", n_runs, min_value=1)
    means, conc = adaptive_hypotheses(calibration, config)
    n_h = means.shape[1]
    s_m = conc[None, :, None, None] * means  # (t, j, a, k)
    counts = np.zeros((n_runs, N_BASKETS, N_BASKETS))
    log_post = np.zeros((n_runs, N_BASKETS, n_h))
    committed = np.full(n_runs, -1)
    steps = np.full(n_runs, config.budget)
    active = np.ones(n_runs, dtype=bool)
    trace = np.full((config.budget, n_runs, N_BASKETS), np.nan)

    def posterior(log_p: np.ndarray) -> np.ndarray:
        p = np.exp(log_p - log_p.max(axis=(1, 2), keepdims=True))
        return p / p.sum(axis=(1, 2), keepdims=True)

    for t in range(config.budget):
        idx = np.flatnonzero(active)  # only runs still deciding are computed
        total = counts[idx].sum(axis=2)  # (m, a)
        # predictive P(class | action, hypothesis): (m, t, j, a, k)
        pred = (s_m[None] + counts[idx][:, None, None]) / (
            conc[None, None, :, None, None] + total[:, None, None, :, None])
        post = posterior(log_post[idx])  # (m, t, j)
        p_target = post.sum(axis=2)
        actions = np.zeros(n_runs, dtype=int)
        if config.action == "info":
            joint = np.einsum("ntj,ntjak->natk", post, pred)  # (m, a, t, k)
            p_class = joint.sum(axis=2)
            cond = joint / np.maximum(p_class[:, :, None, :], 1e-300)
            expected_h = np.sum(p_class * _entropy(cond, axis=2), axis=2)
            actions[idx] = _argmax_random_ties(_entropy(p_target)[:, None] - expected_h, rng)
        else:
            cum = np.cumsum(p_target, axis=1)
            draw = rng.random((idx.size, 1))
            actions[idx] = np.minimum((draw >= cum).sum(axis=1), N_BASKETS - 1)
        classes = np.asarray(decode(actions, rng), dtype=int)
        a_i, k_i = actions[idx], classes[idx]
        log_post[idx] += np.log(pred[np.arange(idx.size), :, :, a_i, k_i])
        counts[idx, a_i, k_i] += 1
        p_target = posterior(log_post[idx]).sum(axis=2)
        trace[t, idx] = p_target
        stop = p_target.max(axis=1) >= config.commit_posterior
        committed[idx[stop]] = p_target.argmax(axis=1)[stop]
        steps[idx[stop]] = t + 1
        active[idx[stop]] = False
        if not active.any():
            break
    logger.debug("adaptive learner (%s): %d of %d runs committed", config.action,
                 int((committed >= 0).sum()), n_runs)
    return LearnerOutcome(committed, steps, trace)
