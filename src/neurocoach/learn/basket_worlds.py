"""Synthetic transfer tasks built from a calibration matrix alone, to choose settings.

A learner for seed 001 may know only the calibration confusion (Tables I-II, or the
simulated observer's cross-validated one). To choose among its settings without
looking at the transfer matrix it is scored on, this module draws *worlds* from the
calibration matrix ``C`` alone, under a stated model of how a transfer may differ:

* the chosen basket ``t`` is uniform over the five baskets;
* the decoded class of action ``a`` reads the error relative to ``t`` with weight
  ``w ~ U(0, 1)`` and the robot's position with weight ``1 - w`` (the two are the
  same thing in the calibration, where the centre basket was always correct);
* an error beyond two baskets, which the calibration never showed, is read as a
  random mixture (``Dirichlet(1, 1)``) of the one- and two-basket errors on its side;
* every row is then perturbed, ``Dirichlet(kappa * row)`` with ``kappa``
  log-uniform in [10, 100] per world (rows that differ from the mean by about 5-15
  percentage points).

:func:`select_by_worlds` runs candidate learners on the same worlds and returns the
one with the largest share of runs that commit to the world's target (fewer median
steps break ties). Nothing here sees a transfer table.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence

import numpy as np

from neurocoach._validate import InputError, check_int
from neurocoach.learn.basket_learners import N_BASKETS, LearnerOutcome, check_confusion

logger = logging.getLogger(__name__)

__all__ = ["WorldsDecoder", "draw_worlds", "select_by_worlds"]

KAPPA_RANGE = (10.0, 100.0)


def draw_worlds(calibration, n_worlds: int, rng: np.random.Generator
                ) -> tuple[np.ndarray, np.ndarray]:
    """Draw transfer matrices and targets from the calibration matrix alone.

    Parameters
    ----------
    calibration : array_like, shape (5, 5)
        Rows true class Left-2..Right-2, columns decoded class; fractions.
    n_worlds : int
    rng : numpy.random.Generator

    Returns
    -------
    transfer : ndarray, shape (n_worlds, 5, 5)
        Row = basket reached (0-4), column = decoded class; rows sum to one.
    targets : ndarray of int, shape (n_worlds,)
        The chosen basket of each world (0-4).
    """
    c = check_confusion("calibration confusion", calibration)
    n_worlds = check_int("n_worlds", n_worlds, min_value=1)
    targets = rng.integers(N_BASKETS, size=n_worlds)
    weights = rng.random(n_worlds)
    kappa = np.exp(rng.uniform(*np.log(KAPPA_RANGE), size=n_worlds))
    transfer = np.empty((n_worlds, N_BASKETS, N_BASKETS))
    for i in range(n_worlds):
        for a in range(N_BASKETS):
            err = a - int(targets[i])
            if abs(err) > 2:
                side = int(np.sign(err))
                v = rng.dirichlet([1.0, 1.0])
                rel_row = v[0] * c[2 + 2 * side] + v[1] * c[2 + side]
            else:
                rel_row = c[err + 2]
            row = weights[i] * rel_row + (1.0 - weights[i]) * c[a]
            transfer[i, a] = rng.dirichlet(kappa[i] * row + 1e-3)
    return transfer, targets


class WorldsDecoder:
    """Decoder for a batch of runs where run ``i`` lives in world ``i``.

    Parameters
    ----------
    transfer : ndarray, shape (n_runs, 5, 5)
        Per run, the transfer matrix it draws decoded classes from.
    """

    def __init__(self, transfer: np.ndarray) -> None:
        transfer = np.asarray(transfer, dtype=float)
        if transfer.ndim != 3 or transfer.shape[1:] != (N_BASKETS, N_BASKETS):
            raise InputError(f"transfer must have shape (n_runs, 5, 5); got {transfer.shape}.")
        self._cum = np.cumsum(transfer, axis=2)
        self._cum[..., -1] = 1.0
        self._rows = np.arange(transfer.shape[0])

    def __call__(self, actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Decoded classes (n_runs,) of ``actions`` (n_runs,)."""
        u = rng.random(actions.shape[0])
        cum = self._cum[self._rows, actions]
        return np.minimum((u[:, None] >= cum).sum(axis=1), N_BASKETS - 1)


Runner = Callable[[Callable, int, np.random.Generator], LearnerOutcome]


def select_by_worlds(calibration, candidates: Sequence[tuple[str, Runner]], n_worlds: int,
                     rng: np.random.Generator) -> tuple[str, dict[str, dict]]:
    """Score candidate learners on calibration-only worlds; return the best name.

    Parameters
    ----------
    calibration : array_like, shape (5, 5)
    candidates : sequence of (name, runner)
        ``runner(decode, n_runs, rng) -> LearnerOutcome``.
    n_worlds : int
        Worlds (one run each) shared by all candidates.
    rng : numpy.random.Generator

    Returns
    -------
    best : str
    scores : dict
        Per candidate ``success_share`` and ``median_steps`` on the worlds.
    """
    if not candidates:
        raise InputError("candidates must name at least one learner.")
    transfer, targets = draw_worlds(calibration, n_worlds, rng)
    seeds = rng.spawn(len(candidates))
    scores = {}
    for (name, runner), child in zip(candidates, seeds, strict=True):
        out = runner(WorldsDecoder(transfer), n_worlds, child)
        scores[name] = {"success_share": float(out.found(targets).mean()),
                        "median_steps": float(np.median(out.steps))}
    best = max(scores, key=lambda n: (scores[n]["success_share"], -scores[n]["median_steps"]))
    logger.info("calibration-only worlds chose %s: %s", best, scores)
    return best, scores
